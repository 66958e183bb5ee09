# The reference scenario of the paper (docs/paper.md §1), exactly.
max_steps: 200
wind:
  kind: grid
  shape: [2, 2, 3]
  direction_deg: [[[0, 180, 180], [0, 180, 180]], [[0, 180, 180], [0, 180, 180]]]
  speed: [[[0.01, 0.05, 0.05], [0.01, 0.05, 0.05]], [[0.01, 0.05, 0.05], [0.01, 0.05, 0.05]]]
  convention: math
  lookup: nearest
balloon:
  start: [0.5, 0.5, 0.0]
  vertical_speed: 0.025
task:
  id: jdg
  goal: [0.4, 0.5, 0.0]
  radius: 0.03
