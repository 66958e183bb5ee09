# Hesitation Waltz in the paper's wind: two goals, reaching either counts.
name: hwz
max_steps: 200
wind:
  kind: grid
  shape: [2, 2, 3]
  direction_deg: [[[0, 180, 180], [0, 180, 180]], [[0, 180, 180], [0, 180, 180]]]
  speed: [[[0.01, 0.05, 0.05], [0.01, 0.05, 0.05]], [[0.01, 0.05, 0.05], [0.01, 0.05, 0.05]]]
balloon:
  start: [0.5, 0.5, 0.0]
  vertical_speed: 0.025
task:
  id: hwz
  goals: [[0.4, 0.5, 0.0], [0.7, 0.5, 0.0]]
  radius: 0.03
