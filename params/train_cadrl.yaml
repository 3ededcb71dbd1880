# cadrl (baseline) on the paper's setting: circle crossing, 10 humans (half ORCA, half Social Force).
# Every key left out takes the paper's value (DESIGN §5); see `camrl::train::TrainConfig`.
# The paper's schedule with the recipe of docs/training.md (its departures from the paper are
# marked `recipe:` and argued in docs/decisions.md).
name: cadrl
model: cadrl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: models/runs
# recipe: train the robot as deployed, with camrl_nav's limits (params/camrl_nav.yaml).
robot_limits:
  max_speed: 1.0
  max_accel: 2.0
gamma: 0.9
batch_size: 100
memory_capacity: 100000
optimizer: sgd
momentum: 0.9
# recipe: clip the gradient norm (the ReLU MLPs diverge at lr 0.01 on 16 m crossings without it).
max_grad_norm: 10.0
checkpoint_interval: 100
imitation:
  episodes: 3000
  epochs: 50
  learning_rate: 0.01
  safety_space: 0.15
  # The imitation phase of this schedule, run once (models/runs/cadrl/log.csv of the last
  # session): RL starts from it.
  from_model: models/imitation/cadrl_il.safetensors
# recipe: eq. 5 with the goal before the discomfort (CrowdNav's order; docs/training.md).
train_sim:
  goal_first: true
rl:
  episodes: 10000
  learning_rate: 0.001
  batches_per_episode: 100
  epsilon_start: 0.5
  epsilon_end: 0.1
  epsilon_decay_episodes: 5000
  target_update_interval: 50
  validation_interval: 500
  validation_cases: 300   # recipe: 300, not 100 (standard error 0.05 -> 0.03)
  pipeline: true
  # recipe: a predicted collision or goal is scored by its reward alone (docs/training.md).
  lookahead_value_after_terminal: false
  # recipe: every bootstrapped value capped by what the goal can still pay (docs/decisions.md).
  value_bound: true
  # recipe: actions that, held, would touch a human within 1.5 s are ruled out while another
  # stays clear (docs/decisions.md).
  lookahead_collision_horizon: 1.5
