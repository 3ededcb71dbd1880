# RL probe (issue 10): ~1 000 RL episodes from the imitation model, 300 validation cases
# every 500 episodes. As p14 (terminal-aware lookahead with goal_first, the paper's epsilon
# schedule) but every stored state's target is the greedy one-step backup
# max_a [r(s,a) + gamma_bar * V_target(s'_a)] with the simulator's next human states, instead
# of the TD target along the epsilon-greedy trajectory: tests whether the drift to waiting
# is the value of the exploring behaviour (at epsilon 0.5 almost no episode succeeds) being
# learned as the value of the state.
name: p16_greedy_backup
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
  validation_interval: 500
  validation_cases: 300
  lookahead_value_after_terminal: false
  targets: greedy_backup
