# Judge Declared Goal on a real-wind site: 10 km × 10 km, from the ground to 1,500 m above it,
# one-minute steps, flown in the winds of a morning sounding (winds/example-sounding.txt, an
# invented sounding in the University of Wyoming text-list format). Near the ground the wind
# comes from the south-west (the balloon drifts north-east), aloft from the north-west (it
# drifts south-east): a pilot steers by choosing the altitude.
name: sounding
max_steps: 90                  # 90 one-minute steps: a flight of an hour and a half
actions: 3                     # descend, hold, climb
site:
  name: example site
  size_m: 10000                # x runs 10 km east, y 10 km north
  floor_m: 0                   # the cube's floor is the ground ...
  ceiling_m: 1500              # ... and its top 1,500 m above it
  altitudes: agl               # ground height: the sounding's surface (236 m above sea level)
  step_s: 60
  vertical_speed_ms: 1.0       # 60 m per step: 0.04 of the cube's height
wind:
  kind: sounding
  file: winds/example-sounding.txt
balloon:
  start: [0.15, 0.5, 0.0]      # 1.5 km east, 5 km north, on the ground
task:
  id: jdg
  goal: [0.7, 0.55, 0.0]        # 5.5 km east of the launch and 500 m north, on the ground
  radius: 0.03                 # 300 m (3-D, in cube units)
