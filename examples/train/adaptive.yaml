# The paper's adaptive curriculum on the reference scenario (docs/paper.md §2), with the paper's PPO.
# ballooncomp train examples/train/adaptive.yaml --out runs/adaptive
scenario: paper
preset: paper
curriculum:
  schedule: adaptive
  threshold: 0.75
  max_iterations: 100
seed: 0
