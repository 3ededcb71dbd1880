# RL probe (issue 10): ~1 000 RL episodes from the imitation model, 300 validation
# cases every 500 episodes. Terminal-aware lookahead, epsilon 0.1 throughout (as p7) and a
# 10x lower RL learning rate (1e-4): is the drift of p6 and p7 to timid policies the noise of
# large TD steps?
name: p9_low_lr
model: cam_rl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
imitation:
  from_model: models/imitation/cam_rl_il.safetensors
rl:
  episodes: 1000
  learning_rate: 0.0001
  epsilon_start: 0.1
  epsilon_end: 0.1
  validation_interval: 500
  validation_cases: 300
  lookahead_value_after_terminal: false
