name: sarl
output_dir: models/runs
model: sarl
net: null
scenario: circle
humans: 10
preset: paper
train_sim:
  time_limit: null
  discomfort_time_scaled: null
  robot_visible: null
  goal_first: true
  social_force_max_speed_factor: null
robot_limits:
  max_speed: 1.0
  max_accel: 2.0
seed: 0
gamma: 0.9
batch_size: 100
memory_capacity: 100000
optimizer: sgd
momentum: 0.9
max_grad_norm: 10.0
checkpoint_interval: 100
imitation:
  episodes: 3000
  epochs: 50
  learning_rate: 0.01
  safety_space: 0.15
  from_model: models/imitation/sarl_il.safetensors
  limited_demonstrator: false
rl:
  episodes: 10000
  learning_rate: 0.001
  batches_per_episode: 100
  epsilon_start: 0.5
  epsilon_end: 0.1
  epsilon_decay_episodes: 5000
  target_update_interval: 50
  validation_interval: 500
  validation_cases: 300
  pipeline: true
  store_timeouts: false
  timeout_penalty: null
  targets: td
  value_bound: true
  lookahead_humans: constant_velocity
  lookahead_value_after_terminal: false
