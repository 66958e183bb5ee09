scenario:
  name: paper
  max_steps: 200
  actions: 2
  observation: dict
  wind:
    kind: grid
    shape:
    - 2
    - 2
    - 3
    direction_deg:
    - - - 0.0
        - 180.0
        - 180.0
      - - 0.0
        - 180.0
        - 180.0
    - - - 0.0
        - 180.0
        - 180.0
      - - 0.0
        - 180.0
        - 180.0
    speed:
    - - - 0.01
        - 0.05
        - 0.05
      - - 0.01
        - 0.05
        - 0.05
    - - - 0.01
        - 0.05
        - 0.05
      - - 0.01
        - 0.05
        - 0.05
    convention: math
    lookup: nearest
  balloon:
    start:
    - 0.5
    - 0.5
    - 0.0
    vertical_speed: 0.025
    descent_ratio: 1.0
  task:
    id: jdg
    reward: null
    result_scale: null
    goal:
    - 0.4
    - 0.5
    - 0.0
    radius: 0.03
    goal_area: null
preset: fast
ppo:
  num_envs: 8
  steps_per_iteration: 512
  epochs: 10
  minibatch_size: 128
  learning_rate: 0.0015
  gamma: 0.99
  gae_lambda: 0.95
  clip: 0.1
  grad_clip_value: 0.5
  grad_clip_norm: null
  entropy_coef: 0.02
  normalize_advantages: true
  orthogonal_init: true
  hidden:
  - 128
  - 64
  - 32
  activation: relu
  shared_network: false
curriculum:
  schedule: fast
  values: null
  parameter: balloon.vertical_speed
  threshold: 0.75
  max_iterations: 100
  max_steps: null
  test:
    steps: 5000
    envs: 10
    greedy: true
    episodes: 10
  adaptive:
    start: 0.25
    goal: 0.025
    samples: 20
    reward_min: 0.2
    reward_max: 0.5
    snap: 1.01
    sampling_iterations: 10
seed: 0
trial: 0
exploration:
  kind: none
  scale: 0.05
  cell: 0.05
device: cpu
balloons: 1
