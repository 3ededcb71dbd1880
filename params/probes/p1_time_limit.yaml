# RL probe (issue 10): ~1 000 RL episodes from the imitation model, 300 validation
# cases every 500 episodes. Cause 1 (exploration vs episode length): a 60 s limit for training episodes.
name: p1_time_limit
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
rl:
  episodes: 1000
  validation_interval: 500
  validation_cases: 300
