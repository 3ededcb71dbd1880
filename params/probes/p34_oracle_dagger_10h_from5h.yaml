# Probe p34 (issue 10): oracle relabelling on the 10-human circle from the 5-human model's
# weights (p31: fastest of the shipped weights, 19.6 s on the 10-human test cases, but 2.8 %
# collisions on validation), with a stricter behaviour in training and in the file: the shipped
# lookahead plus the 2 m start escape and a 4.5 s collision horizon (with which p31's weights
# validate at 0.986 / 0.014 in 19.76 s). Question: do 300 relabelled 10-human episodes keep that
# time and bring collisions to the shipped file's level (validation 0.008), where p30 (from the
# ORCA weights, 3.5 s, no escape) doubled them?
name: p34_oracle_dagger_10h_from5h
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
  from_model: models/probes/p31_oracle_dagger_5h_square/model.safetensors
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
  lookahead_collision_horizon: 4.5
  lookahead_collision_margin: 0.4
  lookahead_collision_prediction: both
  lookahead_collision_margin_speed: 1.0
  lookahead_collision_until_goal: true
  lookahead_start_escape: 2.0
