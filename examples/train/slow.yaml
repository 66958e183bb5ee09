# The paper's slow curriculum on the reference scenario (docs/paper.md §2), with the paper's PPO.
# ballooncomp train examples/train/slow.yaml --out runs/slow
scenario: paper
preset: paper
curriculum:
  schedule: slow
  threshold: 0.75
  max_iterations: 100
seed: 0
