# The fast curriculum with our own PPO tuning (the `fast` preset).
# ballooncomp train examples/train/fast-ours.yaml --out runs/fast-ours
scenario: paper
preset: fast
curriculum:
  schedule: fast
seed: 0
