# RL probe (issue 10): as p14_timeout_terminal, and the reward's trade-off rebalanced:
# discomfort paid per second (x dt, CrowdNav's and SARL's reading) and a timeout costing
# as much as a collision (-0.1), so that waiting out the clock is no longer free.
name: p15_reward_fixes
model: cam_rl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
train_sim:
  goal_first: true
  discomfort_time_scaled: true
imitation:
  from_model: models/imitation/cam_rl_il.safetensors
rl:
  episodes: 1000
  validation_interval: 500
  validation_cases: 300
  lookahead_value_after_terminal: false
  timeout_penalty: -0.1
