# Writes the shipped 5-human cam_rl model (issue 10): probe p31's weights (oracle relabelling on
# the 5-human circle, then square) with ship_cam_rl_escape's lookahead recorded in the file — the
# same rules as every shipped network, the start escape included (docs/decisions.md). No training:
# 0 RL episodes; 300 validation cases (5-human circle). The result is
# runs/probes/ship_cam_rl_5h_escape/imitation.safetensors -> models/cam_rl_5h.safetensors.
name: ship_cam_rl_5h_escape
model: cam_rl
scenario: circle
humans: 5
preset: paper
seed: 0
output_dir: runs/probes
imitation:
  from_model: models/probes/p31_oracle_dagger_5h_square/model.safetensors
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
