# Flying on a forecast (docs/uncertainty.md): Judge Declared Goal at Norman, briefed with the
# morning's sounding while each episode flies it with drawn errors. A reverse curriculum on the
# goal's radius (10 km down to the task's 800 m), then the final radius five times more: each
# task trains until a greedy test of 30 episodes (other drawn truths each time) lands half of
# them, or 300,000 steps. The drawn truths make a sample noisy, so PPO collects 4,096 steps
# from 32 environments per iteration (the fast preset's 512 from 8 suit the deterministic
# reference world). The agent is the best model of the last task; the test episodes' truths
# (seeds 1000 on in docs/uncertainty.md) are never trained on: training draws its episodes
# from the trial's seed.
# ballooncomp train examples/train/forecast.yaml --out runs/forecast
# ballooncomp eval runs/forecast --as-pilots --scenario examples/scenarios/forecast_sounding.yaml --episodes 200 --seed 1000
scenario: ../scenarios/forecast_sounding.yaml
preset: fast
ppo:
  num_envs: 32
  steps_per_iteration: 4096
  minibatch_size: 512
curriculum:
  schedule: custom
  parameter: task.radius
  values: [0.25, 0.15, 0.1, 0.07, 0.05, 0.035, 0.025, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02]
  threshold: 0.5
  max_iterations: 100000
  max_steps: 300000
  total_steps: 3000000
  test:
    episodes: 30
    envs: 10
seed: 0
