# Imitation probe (issue 10): the paper's imitation phase (3 000 ORCA demonstrations, 50
# epochs, lr 0.01) with the demonstrator's commands through the node's limits (1 m/s,
# 2 m/s^2), validated as deployed (limits in the lookahead) on 300 cases. Does a value learnt
# from a base that cannot change velocity instantly do better under the limits than the
# unlimited imitation model (SR 0.73 on the same cases)?
name: p10_il_limited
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
  limited_demonstrator: true
rl:
  episodes: 0
  validation_cases: 300
  lookahead_value_after_terminal: false
