# The lstm_rl baseline as its imitation phase left it (models/runs/lstm_rl/imitation.safetensors:
# the paper's 3 000 demonstrations x 50 epochs), with the recipe's lookahead recorded in the
# file: terminal-aware, goal first, values capped by the geometric bound (rl.value_bound).
# No training: imitation.from_model and 0 RL episodes; 300 validation cases. The result is
# runs/probes/ship_lstm_rl_bound/imitation.safetensors.
name: ship_lstm_rl_bound
model: lstm_rl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
max_grad_norm: 10.0
imitation:
  from_model: models/runs/lstm_rl/imitation.safetensors
train_sim:
  goal_first: true
rl:
  episodes: 0
  validation_cases: 300
  lookahead_value_after_terminal: false
  value_bound: true
