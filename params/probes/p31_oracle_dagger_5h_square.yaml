# Probe p31 (issue 10): p29's oracle relabelling continued on the 5-human *square* crossing,
# from cam_rl_5h.safetensors (p29's result: circle 5 h 0.990 on test, square 5 h 0.978). The
# square crossing's failures are its own states (humans crossing the robot's line from the
# sides, goals on the far side of the square); 300 more relabelled episodes there, then both
# crossings are checked on validation so a gain on one is not paid for on the other.
name: p31_oracle_dagger_5h_square
model: cam_rl
scenario: square
humans: 5
preset: paper
seed: 0
output_dir: runs/probes
imitation:
  demonstrator: oracle
  safety_space: 0.20
  episodes: 1000
  from_model: models/cam_rl_5h.safetensors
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
