# The paper's fast curriculum on the reference scenario (docs/paper.md §2), with the paper's PPO.
# ballooncomp train examples/train/fast.yaml --out runs/fast
scenario: paper
preset: paper
curriculum:
  schedule: fast
  threshold: 0.75
  max_iterations: 100
seed: 0
