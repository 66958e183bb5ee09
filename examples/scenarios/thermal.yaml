# A hot-air balloon that answers late: Judge Declared Goal at Norman, Oklahoma, on the morning
# of 22 May 2011 (the sounding's winds and air), flown by an AX-7 of 2,180 m³ whose burner and
# vent heat and cool the envelope (docs/uncertainty.md, "The thermal balloon"). A burn step
# runs the burner for 20 s of the minute: floating takes one burn in about two steps, so the
# pilot climbs, holds and descends by how often it burns, and the balloon answers a minute later.
name: thermal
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
balloon:
  kind: thermal
  start: [0.5, 0.1, 0.0]
  envelope:
    burn_s: 20
task:
  id: jdg
  goal: [0.6, 0.43, 0.0]       # 13 km north of the launch, 4 km east (forecast_sounding's
  radius: 0.02                 # goal, 2 km further west, is out of this balloon's reach)
