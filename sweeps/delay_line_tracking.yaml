# Command delay against tracking error: Kanayama line tracking (line_tracking) with the controller's
# twist held back 0..5 control periods (0..50 ms) before the inner loop gets it.
#   wmrsim sweep sweeps/delay_line_tracking.yaml -o out/robustness/delay_line_tracking.jsonl --workers 2
#   python scripts/robustness_table.py out/robustness/*.jsonl -o out/robustness
scenario: ../scenarios/line_tracking.yaml
axes:
  delay.command: [0, 1, 2, 3, 4, 5]
