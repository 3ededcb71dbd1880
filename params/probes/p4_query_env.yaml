# RL probe (issue 10): ~1 000 RL episodes from the imitation model, 300 validation
# cases every 500 episodes. Cause 4 (lookahead vs targets): the sampling lookahead sees the simulator's next human states.
name: p4_query_env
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
  lookahead_humans: simulator
