# Probe p28 (issue 10): imitation of the oracle held to the node's limits. As p23 (oracle
# demonstrations, 0.15 m clearance, 3 000 x 50 epochs, no RL), but the oracle plans within
# camrl_nav's max_speed 1.0 m/s and max_accel 2.0 m/s² (a node of its search carries the
# robot's velocity; policy/oracle.rs), so the value targets are returns of crossings the base
# as deployed can drive; the same limits in the lookahead of validation and in the model.
# Why: p23's weights with the shipped lookahead score 0.976 / 0.018 / 0.006 raw but
# 0.946 / 0.046 / 0.008 through the node's limits; issue 10 asks for training with the limits
# when they cost more than 0.01 SR. Lookahead as shipped (3.5 s, 0.4 m, straight + ORCA-rolled-out).
name: p28_oracle_il_limited
model: cam_rl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
robot_limits:
  max_speed: 1.0
  max_accel: 2.0
imitation:
  demonstrator: oracle
  safety_space: 0.15
  limited_demonstrator: true
train_sim:
  goal_first: true
rl:
  episodes: 0
  validation_cases: 300
  lookahead_value_after_terminal: false
  value_bound: true
  lookahead_collision_horizon: 3.5
  lookahead_collision_margin: 0.4
  lookahead_collision_prediction: both
