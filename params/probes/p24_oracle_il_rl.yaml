# RL probe (issue 10): 500 RL episodes from the oracle-imitation model of p23
# (runs/probes/p23_oracle_il/imitation.safetensors, which validates at 0.95 / 0.03 / 0.01 in
# 19.2 s with a 3.5 s collision horizon and a 0.4 m margin, where ORCA imitation takes 21.9 s).
# The replay memory is refilled with the oracle's 3 000 demonstrations (as p23 collected
# them); otherwise as p22 (terminal-aware, goal first, value bound, TD targets, the paper's
# epsilon schedule), with that horizon and margin in the behaviour and in the model.
# Tests whether RL's drift toward caution, which slowed ORCA imitation, makes this bolder
# value safer.
name: p24_oracle_il_rl
model: cam_rl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
train_sim:
  goal_first: true
imitation:
  demonstrator: oracle
  safety_space: 0.15
  from_model: models/probes/p23_oracle_il/imitation.safetensors
rl:
  episodes: 500
  validation_interval: 250
  validation_cases: 300
  lookahead_value_after_terminal: false
  value_bound: true
  lookahead_collision_horizon: 3.5
  lookahead_collision_margin: 0.4
