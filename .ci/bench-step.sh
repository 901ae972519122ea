#!/usr/bin/env bash
# CI step: the regression benchmark (quick suite) against benchmarks/baseline.json.
# Called by .ci/run from the repository root, after `pip install -e '.[test]'` in its venv.
# Exit status: 0 no regression, 1 a regression (scenario, case, metric, baseline and now are printed),
# 2 bad input (missing baseline, bad tolerance file). A Markdown summary goes to $BENCH_SUMMARY
# (default: bench-summary.md; on GitHub Actions point it at $GITHUB_STEP_SUMMARY).
set -euo pipefail
PYTHON="${PYTHON:-python}"
# the committed files, named explicitly (the installed copies are the same files in an editable install)
"$PYTHON" -m wmrsim.cli bench --quick --baseline benchmarks/baseline.json --tolerances benchmarks/tolerances.yaml \
    --markdown "${BENCH_SUMMARY:-bench-summary.md}"
