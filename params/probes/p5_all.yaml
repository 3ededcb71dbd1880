# RL probe (issue 10): ~1 000 RL episodes from the imitation model, 300 validation
# cases every 500 episodes. All five changes together (the candidate recipe).
name: p5_all
model: cam_rl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
imitation:
  from_model: models/imitation/cam_rl_il.safetensors
train_sim:
  time_limit: 60
  discomfort_time_scaled: true
rl:
  episodes: 1000
  validation_interval: 500
  validation_cases: 300
  store_timeouts: true
  lookahead_humans: simulator
  lookahead_value_after_terminal: false
