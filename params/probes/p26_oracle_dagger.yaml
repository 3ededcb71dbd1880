# Probe p26 (issue 10): oracle relabelling (DAgger for the value network) from the p23
# imitation model (oracle demonstrations kept 0.15 m from the humans; p25's 0.30 m made the
# policy slower, 21.4 s on validation, without fewer collisions). Each RL episode is
# driven by the learned lookahead (3.5 s horizon, 0.4 m margin, as deployed) with a small ε,
# and every second visited state is valued by the oracle's crossing from there with 0.20 m
# clearance, the discomfort distance (`rl.targets: oracle`, train::relabel): the network learns the states its
# own policy reaches, valued as the best crossing from them, instead of the ε-greedy
# behaviour's return (TD) that drifts toward waiting. The memory starts with oracle
# demonstrations at the same 0.20 m clearance.
name: p26_oracle_dagger
model: cam_rl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
imitation:
  demonstrator: oracle
  safety_space: 0.20
  from_model: models/probes/p23_oracle_il/imitation.safetensors
train_sim:
  goal_first: true
rl:
  episodes: 600
  targets: oracle
  oracle_stride: 2
  epsilon_start: 0.2
  epsilon_end: 0.05
  epsilon_decay_episodes: 600
  validation_interval: 300
  validation_cases: 300
  lookahead_value_after_terminal: false
  value_bound: true
  lookahead_collision_horizon: 3.5
  lookahead_collision_margin: 0.4
