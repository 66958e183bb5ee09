# One agent for many goals and vertical speeds (examples/scenarios/multi_goal.yaml: both drawn
# every episode, both in the observation). No curriculum: one task, trained until the greedy
# agent lands on 90 % of a 50-episode test (drawn goals and speeds) or for 2,000,000 steps.
# ballooncomp train examples/train/multi_goal.yaml --out runs/multi_goal
# ballooncomp eval runs/multi_goal --held-out 100     # 100 held-out episodes, seeds 1000 on
scenario: ../scenarios/multi_goal.yaml
preset: fast
curriculum:
  schedule: custom
  parameter: task.radius
  values: [0.03]
  threshold: 0.9
  max_iterations: 100000
  max_steps: 2000000
  test: {greedy: true, envs: 50, episodes: 50}
exploration: {kind: count}
seed: 0
