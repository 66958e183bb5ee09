# Training for a real forecast/truth pair: Judge Declared Goal at Norman, Oklahoma, briefed
# with the sounding of the evening of 3 May 1999, each episode flying it with drawn errors (those
# of forecast_sounding.yaml). An agent trained here never meets the 22 May 2011 sounding, the
# truth of forecast.yaml (the same briefing, launch and goal): docs/uncertainty.md flies it there.
name: forecast_1999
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
  file: winds/OUN_1999-05-04_00Z.csv
  levels: 15
wind_observation: forecast
felt_steps: 8                  # the agent remembers the winds felt in its last 8 steps
wind_randomization:
  rotation_deg: 10
  speed_scale: [0.85, 1.15]
  layer_rotation_deg: 10
  layer_speed_sd: 0.15
  correlation: 0.33
balloon:
  start: [0.5, 0.1, 0.0]
task:
  id: jdg
  goal: [0.55, 0.45, 0.0]      # 14 km north of the launch, 2 km east
  radius: 0.02
