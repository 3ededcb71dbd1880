# RL probe (issue 10): ~1 000 RL episodes from the imitation model, 300 validation
# cases every 500 episodes. Cause 3 (discomfort per step): eq. 5's discomfort x dt, as CrowdNav's and SARL's code.
name: p3_discomfort_dt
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
  episodes: 1000
  validation_interval: 500
  validation_cases: 300
