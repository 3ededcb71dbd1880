# Writes the shipped cam_rl model (issue 10): the imitation weights (models/imitation/cam_rl_il.safetensors,
# the paper's 3 000 demonstrations x 50 epochs) with the lookahead they are run with recorded in
# the file — ship_cam_rl_standing's (terminal-aware, goal first, value bound, a 3.5 s collision
# horizon preferring 0.4 m of clearance over the humans' straight and ORCA-rolled-out paths, the
# margin shrinking with a human's speed below 1 m/s, each held action checked until the goal)
# plus one rule for the start: at the first decision of an episode, when a human is within 2 m
# of the robot, step away from the nearest one (`lookahead_start_escape`, docs/decisions.md).
# No training: 0 RL episodes; 300 validation cases. The result is
# runs/probes/ship_cam_rl_escape/imitation.safetensors -> models/cam_rl.safetensors.
name: ship_cam_rl_escape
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
  lookahead_collision_margin_speed: 1.0
  lookahead_collision_until_goal: true
  lookahead_start_escape: 2.0
