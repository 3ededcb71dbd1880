# Probe p33 (issue 10): p30 with a growing clearance — oracle relabelling on the 10-human circle
# from the shipped weights and lookahead, the oracle keeping 0.20 m from every human for the next
# step and 0.10 m more per second ahead in its plan, up to 0.50 m (imitation.clearance_growth,
# max_clearance). p26/p30/p31/p32 doubled the 10-human collisions: the oracle's 0.20 m passes
# are too close for a robot that cannot see the future; this values states by crossings that
# are close only where the future is near.
name: p33_oracle_dagger_10h_growing
model: cam_rl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
imitation:
  demonstrator: oracle
  safety_space: 0.20
  clearance_growth: 0.10
  max_clearance: 0.50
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
