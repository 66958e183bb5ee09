# Flying on a forecast, a second task type: Hesitation Waltz at Norman on the morning of 22 May
# 2011, briefed and drawn as forecast_sounding.yaml (the same site, launch and errors); a landing
# within 800 m of any of three goals succeeds, the nearest goal's distance is the result.
# docs/uncertainty.md flies the planner (open loop), the MPC pilot, the oracle and trained
# agents here.
name: forecast_hwz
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
  id: hwz
  goals:                       # 14 km north and 2 km east; 16 km north, 4 km west; 12 km north, 8 km east
    - [0.55, 0.45, 0.0]
    - [0.4, 0.5, 0.0]
    - [0.7, 0.4, 0.0]
  radius: 0.02                 # 800 m
