# RL probe (issue 10): ~1 000 RL episodes from the imitation model, 300 validation cases
# every 250 episodes. As p17 (terminal-aware lookahead, goal_first, value bound, TD targets,
# the paper's epsilon schedule), with 50 000 demonstration transitions kept in the memory for
# good (rl.demonstrations_kept, DQfD-style): with the paper's ring buffer the ~1 000 RL
# episodes of a probe push the last demonstrations out just as validation drifts. Tests
# whether anchoring half of every mini-batch to earned ORCA returns stops the drift.
name: p21_keep_demos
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
  demonstrations_kept: 50000
