# The reference world (the paper's wind grid: a weak east wind below a third of the height, a
# strong west wind above) with a new goal and a new vertical speed every episode: the agent
# sees both in its observation and must fly to any goal at any speed. Winds blow along x only,
# so goals lie on the balloon's line y = 0.5, anywhere from x = 0.05 to 0.95 on the ground.
name: multi_goal
max_steps: 200
actions: 2
wind:
  kind: grid
  shape: [2, 2, 3]
  direction_deg:
  - - [0.0, 180.0, 180.0]
    - [0.0, 180.0, 180.0]
  - - [0.0, 180.0, 180.0]
    - [0.0, 180.0, 180.0]
  speed:
  - - [0.01, 0.05, 0.05]
    - [0.01, 0.05, 0.05]
  - - [0.01, 0.05, 0.05]
    - [0.01, 0.05, 0.05]
  convention: math
  lookup: nearest
balloon:
  start: [0.5, 0.5, 0.0]
  vertical_speed_range: [0.025, 0.25]   # drawn at every launch
task:
  id: jdg
  radius: 0.03
  goal_area: {low: [0.05, 0.5, 0.0], high: [0.95, 0.5, 0.0]}   # drawn at every launch
