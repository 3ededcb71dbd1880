# Writes the shipped CAM-RL model (issue 10): the imitation weights with the lookahead they are
# run with recorded in the file — terminal-aware (predicted collision or goal scored by its
# reward alone), every value capped by the geometric bound (rl.value_bound), and eq. 5 with the goal before the discomfort (CrowdNav's order) — validated
# on 300 cases. No training: `imitation.from_model` and 0 RL episodes. The result is
# runs/probes/ship_cam_rl_bound/imitation.safetensors -> models/cam_rl.safetensors.
name: ship_cam_rl_bound
model: cam_rl
scenario: circle
humans: 10
preset: paper
seed: 0
output_dir: runs/probes
imitation:
  from_model: models/imitation/cam_rl_il.safetensors
train_sim:
  goal_first: true
rl:
  episodes: 0
  validation_cases: 300
  lookahead_value_after_terminal: false
  value_bound: true
