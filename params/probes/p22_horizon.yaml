# RL probe (issue 10): ~1 000 RL episodes from the imitation model, 300 validation cases
# every 250 episodes. As p17 (terminal-aware lookahead, goal_first, value bound, TD targets,
# the paper's epsilon schedule), with the shipped lookahead's 1.5 s collision horizon in the
# behaviour and in the model (rl.lookahead_collision_horizon): the imitation model with it
# validates at 0.96 / 0.04 / 0.00. Tests whether RL improves on the policy as shipped, and
# whether the drift to timeouts persists when the filter already keeps collisions rare.
name: p22_horizon
model: cam_rl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
train_sim:
  goal_first: true
imitation:
  from_model: models/imitation/cam_rl_il.safetensors
rl:
  episodes: 1000
  validation_interval: 250
  validation_cases: 300
  lookahead_value_after_terminal: false
  value_bound: true
  lookahead_collision_horizon: 1.5
