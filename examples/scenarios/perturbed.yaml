# The reference problem (Judge Declared Goal in the paper's grid wind) flown in a wind that is
# not the forecast: each episode draws how the truth differs from the briefing (the paper's
# grid) — a turn of the whole field, a speed factor, a turn of each altitude's wind, correlated
# in altitude. The observation shows the briefing and the wind felt in the last four steps.
# docs/uncertainty.md flies the planner (open loop), the MPC pilot and the oracle here.
name: perturbed
max_steps: 200
balloon:
  start: [0.5, 0.5, 0.0]
  vertical_speed: 0.025
wind:                          # the paper's grid wind (docs/paper.md §1)
  kind: grid
  shape: [2, 2, 3]
  direction_deg: [[[0, 180, 180], [0, 180, 180]], [[0, 180, 180], [0, 180, 180]]]
  speed: [[[0.01, 0.05, 0.05], [0.01, 0.05, 0.05]], [[0.01, 0.05, 0.05], [0.01, 0.05, 0.05]]]
  convention: math
  lookup: nearest
wind_observation: forecast
wind_randomization:
  rotation_deg: 15             # the whole field turned by up to ± 15°
  speed_scale: [0.8, 1.2]      # its speeds scaled by 0.8 to 1.2
  layer_rotation_deg: 10       # each altitude's wind turned by a Gaussian angle of sd 10°
task:
  id: jdg
