# Writes the shipped cam_rl model (issue 10): the imitation weights (models/imitation/cam_rl_il.safetensors,
# the paper's 3 000 ORCA demonstrations x 50 epochs) with the lookahead they are run with
# recorded in the file — terminal-aware, goal first, values capped by the geometric bound, and
# a 3.5 s collision horizon that prefers 0.4 m of clearance (rl.lookahead_collision_margin:
# actions that, held, stay 0.4 m clear of every human for 3.5 s are the candidates; else those
# that do not touch; else the latest contact). Replaces ship_cam_rl_horizon (1.5 s, no margin):
# 500 test cases 0.966 / 0.032 / 0.002 -> 0.968 / 0.010 / 0.022. No training: 0 RL episodes;
# 300 validation cases. The result is runs/probes/ship_cam_rl_margin/imitation.safetensors ->
# models/cam_rl.safetensors.
name: ship_cam_rl_margin
model: cam_rl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
imitation:
  from_model: models/imitation/cam_rl_il.safetensors
train_sim:
  goal_first: true
rl:
  episodes: 0
  validation_cases: 300
  lookahead_value_after_terminal: false
  value_bound: true
  lookahead_collision_horizon: 3.5
  lookahead_collision_margin: 0.4
