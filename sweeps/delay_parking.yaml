# Command delay against parking error: polar_pose parking (parking, 8 starts) with the controller's
# twist held back 0..5 control periods (0..50 ms).
#   wmrsim sweep sweeps/delay_parking.yaml -o out/robustness/delay_parking.jsonl --workers 2
#   python scripts/robustness_table.py out/robustness/*.jsonl -o out/robustness
scenario: ../scenarios/parking.yaml
axes:
  delay.command: [0, 1, 2, 3, 4, 5]
