# Probe p25 (issue 10): p23 (imitation of the oracle, no RL) with the demonstrations kept
# 0.30 m from every human instead of 0.15 m. p23's value was fast (19.1 s on the test cases)
# but bold: 17 collisions in 500 with a 3.5 s horizon and a 0.4 m margin. A wider clearance in
# the demonstrations should keep the learned crossings farther from the humans at a small
# cost in time. Validated with the shipped lookahead (3.5 s horizon, 0.4 m margin).
name: p25_oracle_il_clear30
model: cam_rl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
imitation:
  demonstrator: oracle
  safety_space: 0.30
train_sim:
  goal_first: true
rl:
  episodes: 0
  validation_cases: 300
  lookahead_value_after_terminal: false
  value_bound: true
  lookahead_collision_horizon: 3.5
  lookahead_collision_margin: 0.4
