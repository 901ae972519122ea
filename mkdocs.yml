# The documentation site: `pip install -e '.[docs]' && mkdocs build --strict` (CI builds it so; a
# broken link or a page missing from the nav fails). `mkdocs serve` previews it at localhost:8000.
site_name: wmrsim
site_description: "MuJoCo benchmark for wheeled-mobile-robot motion control - kinematic controllers against real dynamics"
repo_url: https://github.com/wmrsim/wmrsim
edit_uri: ""
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features: [navigation.sections, navigation.top, content.code.copy, search.highlight]
  palette:
    - scheme: default
      primary: teal
markdown_extensions:
  - admonition
  - tables
  - toc: {permalink: true}
  - pymdownx.superfences
  - pymdownx.snippets: {base_path: ["."], check_paths: true}
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options: {show_source: false, docstring_style: sphinx, show_root_heading: true, heading_level: 2,
                    members_order: source, show_signature_annotations: true, separate_signature: true}
hooks:
  - docs/hooks/generated.py
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - User guide:
      - Running scenarios: guide.md
      - Scenario format: scenarios.md
      - Metrics and scores: metrics.md
      - Results and reports: reporting.md
      - Gallery: gallery.md
  - Robots:
      - The robots: robots.md
      - Skid-steer: skidsteer.md
      - Caster: caster.md
  - Controllers: controllers.md
  - Realism:
      - Robustness (sensing, delay, surfaces): robustness.md
      - Tyres: tyres.md
      - Drive trains: drivetrain.md
      - The ball: ball.md
  - Numerics and reproducibility:
      - Numerical truth: numerics.md
      - Reproducibility: reproducibility.md
  - Performance: performance.md
  - Environments (dm_env, Gymnasium): env.md
  - Leaderboard: leaderboard.md
  - Architecture: architecture.md
  - Reference:
      - Command line: reference/cli.md
      - Python API: reference/api.md
      - Sources: references.md
  - Changelog: changelog.md
