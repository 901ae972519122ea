# Leaderboard families (`wmrsim leaderboard`, docs/leaderboard.md).
#
# A family is one job posed as one or more bundled scenarios (e.g. the same circle as a tracking
# task and as a path task): one row of the leaderboard. Every registered controller that the
# scenario loader accepts on one of the family's scenarios (its task types, the robot's abilities)
# enters the row once, on the first such scenario in `scenarios`. A scenario of the suite that no
# family names gets a row of its own (shared with the scenarios that pose the same job), so new
# scenarios, robots and controllers need no entry here.
#
# params: the parameters a controller runs with in this family (tuning "family"); `scenario`
# means "those written in the family's scenario that names this controller". A controller not
# listed runs with its defaults (tuning "default"); one without defaults (open_loop) runs only
# where a family declares them.

# main metric of a row, by the task type of its first scenario, unless the family names one
main_metric:
  tracking: rms_position_error
  path_following: rms_cross_track_error
  pose: final_position_error
  parallel_parking: final_position_error
  wall: rms_cross_track_error
  goalkeeper: radial_error_rms
  goalkeeper_shots: reachable_save_rate

families:
  line:
    description: The 45-degree line from q0 = (3, 1, 0), as a tracking task (reference at 0.3 m/s) and as a path task (v_L = 0.4 m/s, the speed its score asks for).
    scenarios: [line_tracking, line_tracking_path_following, line_tracking_io_linearization]
    main_metric: rms_cross_track_error
    params:
      kanayama: scenario
      io_linearization: scenario
      path_following: scenario
      pure_pursuit: {v_L: 0.4}
      rear_wheel_feedback: {v_L: 0.4}
  circle:
    description: The 1 m circle from 0.5 m outside, as a tracking task and as a path task, both at 0.3 m/s.
    scenarios: [circle_tracking, circle_path_following, circle_tracking_lyapunov]
    main_metric: rms_cross_track_error
    params:
      kanayama: scenario
      lyapunov_tracking: scenario
      path_following: scenario
      pure_pursuit: {v_L: 0.3}
      rear_wheel_feedback: {v_L: 0.3}
  figure8:
    description: The lemniscate of half-width 1.5 m, as a tracking task (one loop in 30 s) and as a path task (v_L = 0.35 m/s, progress tracked through the crossing).
    scenarios: [figure8_tracking, figure8_path_following, figure8_tracking_lyapunov]
    main_metric: rms_cross_track_error
    params:
      kanayama: scenario
      lyapunov_tracking: scenario
      path_following: scenario
      pure_pursuit: {v_L: 0.35}
      rear_wheel_feedback: {v_L: 0.35}
  parking:
    description: Park at the origin from a 1.8 m circle of starts.
    scenarios: [parking]
    params:
      polar_pose: scenario
      chained_form: {rate: 2.0}
  parking_time_varying:
    description: Park from a pure sideways offset and two oblique starts (the case no smooth time-invariant law fixes).
    scenarios: [parking_chained_form, parking_samson]
    params:
      chained_form: scenario
      samson_time_varying: scenario
      polar_pose: {k_rho: 3.0, k_alpha: 8.0, k_beta: -1.5}
  open_loop_exercise:
    description: The textbook wheel-speed exercise's goal pose, open loop against feedback laws.
    scenarios: [open_loop_exercise]
    params:
      open_loop: scenario
      chained_form: {rate: 2.0}
  car_line:
    description: The car on the 45-degree line at 1 m/s.
    scenarios: [car_line_tracking]
    params:
      kanayama: scenario
  car_circle:
    description: The car on a 2 m circle at 2 m/s.
    scenarios: [car_circle_tracking]
    params:
      kanayama: scenario
  car_circle_fast:
    description: The car on the 2 m circle at 3.5 m/s (0.62 g), where its slip tyres make it understeer.
    scenarios: [car_circle_fast]
    params:
      kanayama: scenario
  car_figure8:
    description: The car on a lemniscate of half-width 4.5 m.
    scenarios: [car_figure8_tracking]
    params:
      kanayama: scenario
  car_lap:
    description: The car on a rounded-rectangle lap at 1.5 m/s, as a tracking task and as a path task.
    scenarios: [car_lap_kanayama, car_lap_pure_pursuit, car_lap_stanley]
    main_metric: rms_cross_track_error
    params:
      kanayama: scenario
      pure_pursuit: scenario
      stanley: scenario
      rear_wheel_feedback: {v_L: 1.5}
      path_following: {v_L: 1.5}
