# Flying on a forecast with a balloon that answers late: thermal.yaml's hot-air balloon and
# goal, briefed with the morning's sounding while each episode flies it with the drawn errors
# of forecast_sounding.yaml (4.4 m/s RMS). docs/uncertainty.md flies the planner (open loop),
# the MPC pilot and the oracle here.
name: forecast_thermal
max_steps: 60                  # 60 one-minute steps: an hour
actions: 3                     # vent, idle, burn
site:
  name: Norman, Oklahoma
  size_m: 40000
  floor_m: 0
  ceiling_m: 1500
  altitudes: agl
  step_s: 60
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
  kind: thermal
  start: [0.5, 0.1, 0.0]
  envelope:
    burn_s: 20
task:
  id: jdg
  goal: [0.6, 0.43, 0.0]       # 13 km north of the launch, 4 km east
  radius: 0.02
