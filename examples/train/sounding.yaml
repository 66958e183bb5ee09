# Training on a real-wind site (examples/scenarios/sounding.yaml: a JDG on 10 km × 10 km ×
# 1.5 km, one-minute steps, the winds of a morning sounding). A reverse curriculum over the
# launch point, as in reverse-curriculum RL: the first flights start in the air close to the
# goal, on the way a planned flight takes (`ballooncomp fly` finds one of 25 steps), each later
# one four steps farther back along it, until the balloon launches where the task has it, on
# the ground 5.5 km west of the goal. (z: a multiple of the 0.04 vertical speed.)
# ballooncomp train examples/train/sounding.yaml --out runs/sounding
scenario: ../scenarios/sounding.yaml
# The paper's PPO with a 4× learning rate and GAE λ 0.95, tested by sampling (docs/wind.md has
# its numbers). The `fast` preset, tuned on the reference task, fails here (2026-12-17, seed 0:
# its greedy test never passed from the fourth stage on, and its final agent dives into the
# ground).
preset: paper
ppo: {learning_rate: 0.001, gae_lambda: 0.95}
curriculum:
  schedule: custom
  parameter: balloon.start
  values:
    - [0.6, 0.5, 0.2]      # 4.5 km east of the launch, 300 m up: five minutes from the goal
    - [0.5, 0.5, 0.36]
    - [0.38, 0.55, 0.44]
    - [0.28, 0.57, 0.28]
    - [0.19, 0.55, 0.16]
    - [0.15, 0.5, 0.0]     # the task's launch point
  max_iterations: 100
seed: 0
