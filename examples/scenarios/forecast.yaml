# Flying on a forecast: Judge Declared Goal at Norman, Oklahoma, on the morning of 22 May 2011,
# briefed with another May sounding of the same station (the evening of 3 May 1999). Both have
# the southerly low-level jet of an Oklahoma spring morning, at other speeds and heights: the
# forecast of a pilot who briefs from an analogue day. The observation shows the briefing and
# the wind the balloon felt in its last eight steps; the balloon flies the 2011 sounding.
# docs/uncertainty.md flies the planner (open loop), the MPC pilot and the oracle here.
name: forecast
max_steps: 60                  # 60 one-minute steps: an hour
actions: 3                     # descend, hold, climb
site:
  name: Norman, Oklahoma
  size_m: 40000                # 40 km × 40 km
  floor_m: 0
  ceiling_m: 1500              # the ground to 1,500 m above it
  altitudes: agl               # the ground: the soundings' surface, 345 m above sea level
  step_s: 60
  vertical_speed_ms: 2.0       # 120 m per step
wind:
  kind: sounding
  file: winds/OUN_2011-05-22_12Z.txt
  levels: 15                   # resampled to 15 layers, as the briefing: the same stations
wind_observation: forecast
forecast:
  kind: sounding
  file: winds/OUN_1999-05-04_00Z.csv
  levels: 15
felt_steps: 8                  # the winds felt in the last 8 steps (as forecast_1999.yaml)
balloon:
  start: [0.5, 0.1, 0.0]       # 20 km east, 4 km north, on the ground
task:
  id: jdg
  goal: [0.55, 0.45, 0.0]      # 14 km north of the launch, 2 km east
  radius: 0.02                 # 800 m
