# Probe p32 (issue 10): p31's model (oracle relabelling on 5-human circle, then square) given
# 300 more relabelled episodes on the 10-human *square* crossing. p31 was better than the
# shipped file on every world but one case of the 10-human circle, and faster there
# (19.6 s vs 22.4 s); p30 showed that relabelling on the 10-human circle itself makes the
# policy bolder (collisions doubled). Square crossings mix every direction of approach with
# 10 humans: does that denser practice keep p31's speed and cut its 10-human collisions?
name: p32_oracle_dagger_10h_square
model: cam_rl
scenario: square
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
  lookahead_collision_horizon: 3.5
  lookahead_collision_margin: 0.4
  lookahead_collision_prediction: both
  lookahead_collision_margin_speed: 1.0
  lookahead_collision_until_goal: true
