# RL probe (issue 10): ~1 000 RL episodes from the imitation model, 300 validation
# cases every 500 episodes. Terminal-aware lookahead and a constant, low exploration rate
# (epsilon 0.1 from the start instead of 0.5 -> 0.1): the episodes stay near the policy's own
# crossings, most of them reach the goal within 30 s.
name: p7_low_eps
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
  epsilon_start: 0.1
  epsilon_end: 0.1
  validation_interval: 500
  validation_cases: 300
  lookahead_value_after_terminal: false
