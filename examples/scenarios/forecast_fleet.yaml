# Flying on a forecast in company: forecast_sounding.yaml (Judge Declared Goal at Norman,
# briefed with the morning's sounding, each episode flying it with drawn errors), each balloon
# launched at its own point of a 2 km × 2 km launch field around the launch point, so that a
# fleet's balloons do not fly one flight. Trained with `--balloons 4` and `observe_others`,
# each balloon reads where the others are and the winds they felt (docs/uncertainty.md).
name: forecast_fleet
max_steps: 60                  # 60 one-minute steps: an hour
actions: 3                     # descend, hold, climb
site:
  name: Norman, Oklahoma
  size_m: 40000
  floor_m: 0
  ceiling_m: 1500
  altitudes: agl
  step_s: 60
  vertical_speed_ms: 2.0
wind:
  kind: sounding
  file: winds/OUN_2011-05-22_12Z.txt
  levels: 15
wind_observation: forecast
felt_steps: 8                  # each balloon remembers the winds felt in its last 8 steps
wind_randomization:
  rotation_deg: 10
  speed_scale: [0.85, 1.15]
  layer_rotation_deg: 10
  layer_speed_sd: 0.15
  correlation: 0.33
balloon:
  start: [0.5, 0.1, 0.0]
  launch_area:                 # 2 km × 2 km on the ground around the launch point
    low: [0.475, 0.075, 0.0]
    high: [0.525, 0.125, 0.0]
task:
  id: jdg
  goal: [0.55, 0.45, 0.0]      # 14 km north of the launch, 2 km east
  radius: 0.02
