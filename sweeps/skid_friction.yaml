# Floor friction against the skid-steer's open-loop turns: skid_turn_in_place on five floors, with
# the ICR model (b_eff = chi b) and with the differential-drive model (chi = 1).
#   wmrsim sweep sweeps/skid_friction.yaml -o out/skid_friction/results.jsonl --workers 2
#   wmrsim sweep summarize out/skid_friction/results.jsonl --metric final_heading_error
# 5 frictions x 2 models = 10 cases (about 1 min on 2 cores). The ICR model's heading error stays
# below 0.03 rad on every floor; the diff-drive model's is (pi/2) (1 - 1/chi) = 0.5 rad on all of
# them: chi does not depend on the friction (docs/skidsteer.md).
scenario: ../scenarios/skid_turn_in_place.yaml
axes:
  surface.friction: [0.2, 0.3, 0.5, 0.7, 1.0]
  robot: [skidsteer, skidsteer_diffdrive_model]
