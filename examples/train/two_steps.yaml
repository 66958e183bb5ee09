# The paper's two_steps curriculum on the reference scenario (docs/paper.md §2), with the paper's PPO.
# ballooncomp train examples/train/two_steps.yaml --out runs/two_steps
scenario: paper
preset: paper
curriculum:
  schedule: two_steps
  threshold: 0.75
  max_iterations: 100
seed: 0
