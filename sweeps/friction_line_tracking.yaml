# Floor friction against tracking error: Kanayama line tracking (line_tracking) on a floor of
# sliding friction 0.05..1 (1.0 is the wheels' own: the default). The controller sees the true state.
#   wmrsim sweep sweeps/friction_line_tracking.yaml -o out/robustness/friction_line_tracking.jsonl --workers 2
#   python scripts/robustness_table.py out/robustness/*.jsonl -o out/robustness
scenario: ../scenarios/line_tracking.yaml
axes:
  surface.friction: [0.05, 0.1, 0.2, 0.5, 1.0]
