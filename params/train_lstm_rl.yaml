# lstm_rl (baseline) on the paper's setting: circle crossing, 10 humans (half ORCA, half Social Force).
# Every key left out takes the paper's value (DESIGN §5); see `camrl::train::TrainConfig`.
name: lstm_rl
model: lstm_rl
scenario: circle
humans: 10
preset: paper
seed: 0
gamma: 0.9
batch_size: 100
memory_capacity: 100000
optimizer: sgd
momentum: 0.9
checkpoint_interval: 100
imitation:
  episodes: 3000
  epochs: 50
  learning_rate: 0.01
  safety_space: 0.15
rl:
  episodes: 10000
  learning_rate: 0.001
  batches_per_episode: 100
  epsilon_start: 0.5
  epsilon_end: 0.1
  epsilon_decay_episodes: 5000
  target_update_interval: 50
  validation_interval: 1000
  validation_cases: 100
  pipeline: true
