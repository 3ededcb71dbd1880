# Probe p29 (issue 10): oracle relabelling (DAgger for the value network, as p26) on the
# 5-human circle crossing, from the shipped ORCA-imitation weights with the shipped lookahead
# (3.5 s / 0.4 m horizon over straight and ORCA-rolled-out paths, margin in proportion to speed
# below 1 m/s, checked until the goal). With 5 humans the shipped file's failures are
# timeouts far from any human (detours, loops: the value network extrapolating on states the
# 10-human ORCA demonstrations never reach); here the states its own lookahead visits are
# valued by the oracle's crossing from them (0.20 m clearance, every second state), so those
# states get values. A 5-human model, as the issue allows where the 10-human one falls short.
name: p29_oracle_dagger_5h
model: cam_rl
scenario: circle
humans: 5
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
