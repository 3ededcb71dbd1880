# RL probe (issue 10): ~1 000 RL episodes from the imitation model, 300 validation cases
# every 250 episodes. As p17 (terminal-aware lookahead, goal_first, value bound), but every
# stored state's target is the discounted return its trajectory actually earned
# (rl.targets: monte_carlo), timeouts stored and bootstrapped once at s_T, and epsilon 0.1
# throughout (the returns are those of the behaviour policy, so it stays near the greedy one).
# Tests whether the drift is bootstrapping: TD feeds the network's own extrapolation back as
# its target; Monte-Carlo targets are anchored in rewards, as the imitation targets are.
name: p20_monte_carlo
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
  epsilon_start: 0.1
  epsilon_end: 0.1
  lookahead_value_after_terminal: false
  value_bound: true
  targets: monte_carlo
  store_timeouts: true
