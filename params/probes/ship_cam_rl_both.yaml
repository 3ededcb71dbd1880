# Writes the shipped cam_rl model (issue 10): the imitation weights (models/imitation/cam_rl_il.safetensors,
# the paper's 3 000 ORCA demonstrations x 50 epochs) with the lookahead they are run with
# recorded in the file — as ship_cam_rl_margin (terminal-aware, goal first, value bound, 3.5 s
# collision horizon preferring 0.4 m of clearance) plus `lookahead_collision_prediction: both`:
# an action is clear only if it is clear of the humans' straight paths *and* of their paths
# rolled out by ORCA among themselves (a human dodging another is seen swerving). 500 test
# cases as deployed (node limits) 0.938 / 0.028 / 0.034 -> 0.950 / 0.016 / 0.034; raw
# 0.968 / 0.010 / 0.022 -> 0.962 / 0.012 / 0.026. No training: 0 RL episodes; 300 validation
# cases. The result is runs/probes/ship_cam_rl_both/imitation.safetensors ->
# models/cam_rl.safetensors.
name: ship_cam_rl_both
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
  lookahead_collision_prediction: both
