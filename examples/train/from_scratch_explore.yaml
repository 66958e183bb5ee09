# The final task alone (vertical speed 0.025), no curriculum, with a count-based exploration
# bonus: a step ending where few flights have been pays scale / sqrt(visits) on top of the
# task's reward while training (docs/training.md). The paper's from-scratch experiment with the
# `fast` preset and at most 300,000 training steps; without the bonus it is unreliable (seed 0
# solves it, seed 1 does not in 300,000 steps), with it seeds 0-4 need a median of 32,768.
# ballooncomp train examples/train/from_scratch_explore.yaml --out runs/from_scratch_explore
scenario: paper
preset: fast
curriculum:
  schedule: from_scratch
  max_iterations: 100000
  max_steps: 300000
exploration:
  kind: count
  scale: 0.05
  cell: 0.05
seed: 0
