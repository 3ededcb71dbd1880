# RL probe (issue 10): ~1 000 RL episodes from the imitation model, 300 validation
# cases every 500 episodes. p7 plus the simulator's forecast in the sampling lookahead
# (CrowdNav's query_env) and timed-out episodes stored with a bootstrapped last target.
name: p8_low_eps_forecast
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
  store_timeouts: true
  lookahead_humans: simulator
  lookahead_value_after_terminal: false
