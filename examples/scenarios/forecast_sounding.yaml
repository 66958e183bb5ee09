# Flying on a forecast on a real-wind site: Judge Declared Goal at Norman, Oklahoma, on the
# morning of 22 May 2011, briefed with that morning's sounding while each episode flies it
# with drawn errors: a turn of the whole profile, a speed factor, and a turn and speed error of
# each altitude's wind correlated over a third of the height, of the size a 12-hour forecast
# is wrong by (2 to 4 m/s; docs/uncertainty.md). docs/uncertainty.md flies the planner (open
# loop), the MPC pilot and the oracle here.
name: forecast_sounding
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
