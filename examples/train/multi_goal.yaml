# One agent for many goals and vertical speeds (examples/scenarios/multi_goal.yaml: both drawn
# every episode, both in the observation). No curriculum: one task, trained until the greedy
# agent lands on 98 % of a 100-episode test (drawn goals and speeds) or for 2,000,000 steps.
# Seed 0, 2026-12-17: 231,936 steps; on 100 held-out episodes greedy success 0.950, sampling
# 0.941, the random pilot 0.038 (the planner 1.000), greedy flights 1.00× the planner's.
# ballooncomp train examples/train/multi_goal.yaml --out runs/multi_goal
# ballooncomp eval runs/multi_goal --held-out 100     # 100 held-out episodes, seeds 1000 on
scenario: ../scenarios/multi_goal.yaml
preset: fast
curriculum:
  schedule: custom
  parameter: task.radius
  values: [0.03]
  threshold: 0.98
  max_iterations: 100000
  max_steps: 2000000
  test: {greedy: true, envs: 100, episodes: 100}
exploration: {kind: count}
seed: 0
