# A curriculum over another scenario field: the landing radius shrinks to the paper's 0.03,
# at the final vertical speed, so the balloon must learn the flight with a forgiving goal first.
scenario: paper
preset: paper
curriculum:
  schedule: custom
  parameter: task.radius
  values: [0.2, 0.12, 0.08, 0.05, 0.03]
seed: 0
