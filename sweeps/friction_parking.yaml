# Floor friction against parking error: polar_pose parking (parking, 8 starts) on a floor of
# sliding friction 0.05..1 (1.0 is the wheels' own: the default).
#   wmrsim sweep sweeps/friction_parking.yaml -o out/robustness/friction_parking.jsonl --workers 2
#   python scripts/robustness_table.py out/robustness/*.jsonl -o out/robustness
scenario: ../scenarios/parking.yaml
axes:
  surface.friction: [0.05, 0.1, 0.2, 0.5, 1.0]
