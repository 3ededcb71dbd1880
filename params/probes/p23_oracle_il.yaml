# Probe p23 (issue 10): imitation of the oracle instead of ORCA. The paper's imitation schedule
# (3 000 demonstrations x 50 epochs, lr 0.01) on demonstrations of the oracle (a space-time
# search through the humans' known future, valid because the robot is invisible in training;
# 0.15 m clearance from every human), so the value targets are the returns of near-shortest
# collision-free crossings instead of ORCA's yielding ones. Run with the shipped lookahead
# (terminal-aware, goal first, value bound, 1.5 s collision horizon); no RL; 300 validation
# cases. Compare with ship_cam_rl_horizon (ORCA imitation, same lookahead). The oracle
# demonstrates on a 5 cm lattice with 100 000 expansions (train::imitation): ≈ 0.4 s a case.
name: p23_oracle_il
model: cam_rl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
imitation:
  demonstrator: oracle
  safety_space: 0.15
train_sim:
  goal_first: true
rl:
  episodes: 0
  validation_cases: 300
  lookahead_value_after_terminal: false
  value_bound: true
  lookahead_collision_horizon: 1.5
