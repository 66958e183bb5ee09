# One agent for the competition tasks that exist: every episode draws a task — Judge Declared
# Goal (its goal drawn too, anywhere on the balloon's line on the ground), Hesitation Waltz
# (goals at x = 0.3 and 0.7), Maximum Distance Time (100 steps) — and a vertical speed in
# [0.025, 0.25]. The observation holds every task's entries (t1_, t2_, t3_) and `task_id`, the
# drawn task one-hot. The reference world: the paper's wind grid.
name: multi_task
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
  vertical_speed_range: [0.025, 0.25]
task:
  id: mixture
  tasks:
  - {id: jdg, goal_area: {low: [0.05, 0.5, 0.0], high: [0.95, 0.5, 0.0]}}
  - {id: hwz, goals: [[0.3, 0.5, 0.0], [0.7, 0.5, 0.0]]}
  - {id: xdt, time_limit: 100}
