# RL probe (issue 10): ~1 000 RL episodes from the imitation model, 300 validation cases
# every 500 episodes. As p6_terminal (terminal-aware lookahead, the paper's epsilon
# schedule) with goal_first, and timed-out episodes stored as terminal failures (value 0
# after them) instead of discarded: tests the survivorship reading of cause 2 (only
# lingering episodes that ended well reach the memory).
name: p14_timeout_terminal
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
  timeout_penalty: 0.0
