# Writes the shipped sarl model (issue 10): ship_sarl_escape.yaml's weights and lookahead plus the
# check for humans speeding up (2026-12-24): every held action is also checked against each human
# speeding up along its heading at the rate its speed rose since the last decision, up to 3 m/s
# (`lookahead_collision_acceleration_cap`, docs/decisions.md; chosen on the 500 validation cases,
# models/tables/speeding_up/). Weights unchanged; 0 RL episodes. The result is
# runs/probes/ship_sarl_speeding/imitation.safetensors -> models/sarl.safetensors.
name: ship_sarl_speeding
model: sarl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
max_grad_norm: 10.0
imitation:
  from_model: models/imitation/sarl_il.safetensors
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
  lookahead_collision_acceleration_cap: 3.0
