# RL probe (issue 10): 500 RL episodes from the imitation model, 300 validation cases at 0
# and 500. As p7 (terminal-aware, epsilon 0.1) with eq. 5's discomfort paid per second
# (x dt, CrowdNav's and SARL's code) in training and in the lookahead: does a cheaper
# discomfort stop the drift to waiting that p7 shows (TO 0.07 -> 0.15 at 500)?
name: p13_low_eps_discomfort_dt
model: cam_rl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
imitation:
  from_model: models/imitation/cam_rl_il.safetensors
train_sim:
  discomfort_time_scaled: true
rl:
  episodes: 500
  epsilon_start: 0.1
  epsilon_end: 0.1
  validation_interval: 500
  validation_cases: 300
  lookahead_value_after_terminal: false
