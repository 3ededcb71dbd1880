# RL probe (issue 10): ~1 000 RL episodes from the imitation model, 300 validation
# cases every 500 episodes. Cause 2 (timeouts discarded): truncated episodes stored, bootstrapped on V_target(s_T).
name: p2_timeouts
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
  validation_interval: 500
  validation_cases: 300
  store_timeouts: true
