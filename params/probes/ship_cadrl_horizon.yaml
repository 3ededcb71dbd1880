# Writes the shipped cadrl model (issue 10): the imitation weights (models/imitation/cadrl_il.safetensors,
# the paper's 3 000 demonstrations x 50 epochs) with the lookahead they are run with recorded
# in the file — terminal-aware (a predicted collision or goal scored by its reward alone), goal
# first, values capped by the geometric bound (rl.value_bound), and a 1.5 s collision horizon
# (rl.lookahead_collision_horizon: actions that, held, would touch a human within 1.5 s are
# ruled out while another stays clear). No training: imitation.from_model and 0 RL episodes;
# 300 validation cases. The result is runs/probes/ship_cadrl_horizon/imitation.safetensors ->
# models/cadrl.safetensors.
name: ship_cadrl_horizon
model: cadrl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
max_grad_norm: 10.0
imitation:
  from_model: models/imitation/cadrl_il.safetensors
train_sim:
  goal_first: true
rl:
  episodes: 0
  validation_cases: 300
  lookahead_value_after_terminal: false
  value_bound: true
  lookahead_collision_horizon: 1.5
