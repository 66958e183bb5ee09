# The paper's fast curriculum on the reference scenario (docs/paper.md §2) with our `fast`
# preset: mastery judged on the greedy policy, so the agent it ends with lands for sure.
# ballooncomp train examples/train/fast.yaml --out runs/fast
# The paper's own protocol, one flag away:
# ballooncomp train examples/train/fast.yaml --preset paper --out runs/fast-paper
scenario: paper
preset: fast
curriculum:
  schedule: fast
  threshold: 0.75
  max_iterations: 100
seed: 0
