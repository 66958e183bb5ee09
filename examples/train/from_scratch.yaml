# The paper's from_scratch curriculum on the reference scenario (docs/paper.md §2), with the paper's PPO.
# ballooncomp train examples/train/from_scratch.yaml --out runs/from_scratch
scenario: paper
preset: paper
curriculum:
  schedule: from_scratch
  threshold: 0.75
  max_iterations: 100
seed: 0
