# RL probe (issue 10): ~1 000 RL episodes from the imitation model, 300 validation cases every
# 500 episodes. As p7 (terminal-aware, epsilon 0.1) with gamma 0.99 instead of 0.9. Why: with
# gamma 0.9 per second a success after the typical 22 s is worth 0.9^22 = 0.10 at the start,
# the same as one collision (-0.1), and a timeout costs nothing (return 0), so waiting out
# the crowd until the clock runs out can be the better bet; with 0.99 a success is worth 0.80.
name: p11_gamma99
model: cam_rl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
gamma: 0.99
imitation:
  from_model: models/imitation/cam_rl_il.safetensors
rl:
  episodes: 1000
  epsilon_start: 0.1
  epsilon_end: 0.1
  validation_interval: 500
  validation_cases: 300
  lookahead_value_after_terminal: false
