# Model error against three inner loops, polar-pose parking (parking, two of its starts).
#   wmrsim sweep sweeps/model_error_parking.yaml -o out/model_error/parking.jsonl --workers 2
#   python scripts/model_error_table.py out/model_error/line.jsonl out/model_error/parking.jsonl
# The inner loop's model is -30% to +30% off in mass or in yaw inertia (one at a time; {} is the true
# model); the plant stays true. Computed torque with the true model, with the wrong one, and the
# robust variant; a soft velocity loop (K_c = 5 1/s) so the model matters. 9 x 2 x 2 starts = 36 cases.
scenario: ../scenarios/parking.yaml
set:
  inner_loop.k_v: 5.0
  inner_loop.k_omega: 5.0
axes:
  start: [[0.0, 1.8, 3.1416], [-1.2728, -1.2728, 0.7854]]
  inner_loop.type: [computed_torque, robust_computed_torque]
  inner_loop.model_error:
    - {}
    - {mass: 0.7}
    - {mass: 0.85}
    - {mass: 1.15}
    - {mass: 1.3}
    - {yaw_inertia: 0.7}
    - {yaw_inertia: 0.85}
    - {yaw_inertia: 1.15}
    - {yaw_inertia: 1.3}
