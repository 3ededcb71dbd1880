# Probe p27 (issue 10): p26 (oracle relabelling from the p23 imitation weights) with the
# oracle's clearance 0.40 m (the lookahead's margin) instead of 0.20 m, and a 20 000-state
# memory instead of 100 000, so that the relabelled states, not the demonstrations, make up
# the memory after ≈ 450 episodes (p26's 600 episodes left ≈ 27 % of it relabelled, and
# validation did not move: 0.963 / 0.023 → 0.963 / 0.030). With 0.40 m a state already
# closer than that to a human has no clear first step and is valued as a timeout (0): the
# network is told that tight spots are worth nothing, which p23's boldness needs. 300
# demonstrations only (they are flushed from the small memory anyway).
name: p27_oracle_dagger_clear40
model: cam_rl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
memory_capacity: 20000
imitation:
  episodes: 300
  demonstrator: oracle
  safety_space: 0.40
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
