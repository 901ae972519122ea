name: plugin_go_to_goal
description: The example plugin's controller drives the diff-drive robot to a goal 1.1 m away.
tags: [example]
robot: diffdrive
duration: 8.0
start: [1.0, 0.5, 0.0]
task: {type: pose, goal: [0.0, 0.0, 0.0]}
controller: {type: example_go_to_goal, k_v: 0.8, k_w: 2.0}
limits: {v_max: 0.5, omega_max: 1.5, a_max: 0.8, alpha_max: 3.0}
score:
  final_position_error: {max: 0.02}
