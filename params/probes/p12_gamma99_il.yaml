# Probe (issue 10): the paper's imitation phase (3 000 demonstrations, 50 epochs) and then
# ~1 000 RL episodes as p7 (terminal-aware, epsilon 0.1), all with gamma 0.99 instead of 0.9.
# Why: with gamma 0.9 per second a success after the typical 22 s is worth 0.9^22 = 0.10 at
# the start, as much as one collision (-0.1), and a timeout costs nothing, so waiting out
# the crowd until the clock runs out can be the better bet; with 0.99 a success is worth 0.80.
# (p11_gamma99 started RL from the gamma-0.9 imitation weights and only showed the shock of
# values eight times larger; this probe refits the imitation phase first.)
name: p12_gamma99_il
model: cam_rl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
gamma: 0.99
rl:
  episodes: 1000
  epsilon_start: 0.1
  epsilon_end: 0.1
  validation_interval: 500
  validation_cases: 300
  lookahead_value_after_terminal: false
