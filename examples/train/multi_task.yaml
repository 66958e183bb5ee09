# One agent for several competition tasks (examples/scenarios/multi_task.yaml: the task, JDG's
# goal and the vertical speed drawn every episode; the task id in the observation). No
# curriculum; trained until the greedy agent succeeds on 95 % of a 100-episode test, or for
# 2,000,000 steps.
# ballooncomp train examples/train/multi_task.yaml --out runs/multi_task
# ballooncomp eval runs/multi_task --held-out 100    # per task, beside the planner and random
scenario: ../scenarios/multi_task.yaml
preset: fast
# The fast preset as it was when docs/training.md's multi-task results were measured
# (2026-12-16): one environment, the paper's minibatches, no advantage normalisation.
ppo: {num_envs: 1, steps_per_iteration: 500, minibatch_size: 32, learning_rate: 0.001,
      entropy_coef: 0.01, normalize_advantages: false, orthogonal_init: false}
curriculum:
  schedule: custom
  parameter: max_steps
  values: [200]
  threshold: 0.95
  max_iterations: 100000
  max_steps: 2000000
  test: {greedy: true, envs: 100, episodes: 100}
exploration: {kind: count}
seed: 0
