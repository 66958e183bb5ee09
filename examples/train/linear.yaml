# The paper's linear curriculum on the reference scenario (docs/paper.md §2), with the paper's PPO.
# ballooncomp train examples/train/linear.yaml --out runs/linear
scenario: paper
preset: paper
curriculum:
  schedule: linear
  threshold: 0.75
  max_iterations: 100
seed: 0
