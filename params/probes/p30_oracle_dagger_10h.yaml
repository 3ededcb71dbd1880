# Probe p30 (issue 10): p29 on 10 humans — oracle relabelling (DAgger for the value, as p26) on the
# 10-human circle crossing, from the shipped ORCA-imitation weights with the shipped lookahead
# (3.5 s / 0.4 m horizon over straight and ORCA-rolled-out paths, margin in proportion to speed
# below 1 m/s, checked until the goal). p29 lifted the 5-human circle from 0.970 to 0.990 on
# validation in 300 episodes; here the same on the paper's 10-human world, where the shipped
# file's failures are 6 collisions and 1 timeout of 500 test cases.
name: p30_oracle_dagger_10h
model: cam_rl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
imitation:
  demonstrator: oracle
  safety_space: 0.20
  episodes: 1000
  from_model: models/imitation/cam_rl_il.safetensors
train_sim:
  goal_first: true
rl:
  episodes: 300
  targets: oracle
  oracle_stride: 2
  epsilon_start: 0.2
  epsilon_end: 0.05
  epsilon_decay_episodes: 300
  validation_interval: 150
  validation_cases: 300
  lookahead_value_after_terminal: false
  value_bound: true
  lookahead_collision_horizon: 3.5
  lookahead_collision_margin: 0.4
  lookahead_collision_prediction: both
  lookahead_collision_margin_speed: 1.0
  lookahead_collision_until_goal: true
