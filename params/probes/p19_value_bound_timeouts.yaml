# RL probe (issue 10): ~1 000 RL episodes from the imitation model, 300 validation cases
# every 500 episodes. Terminal-aware lookahead with goal_first, the paper's epsilon schedule,
# TD targets with timed-out episodes stored, bootstrapped on their final state
# (rl.store_timeouts), and every bootstrapped value capped by the geometric bound
# V <= gamma^(d_g - r - v_pref*dt) (rl.value_bound, in the targets and the lookahead): tests
# whether the drift is the value network's extrapolation far from the goal being chased (p16's
# robot drove away from its goal).
name: p19_value_bound_timeouts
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
  store_timeouts: true

