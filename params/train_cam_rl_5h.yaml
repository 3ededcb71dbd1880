# CAM-RL on the paper's 5-human settings (Tables 4-5): circle crossing, 5 humans, the imitation
# phase of the paper's schedule (3 000 ORCA demonstrations x 50 epochs) with the recipe's
# lookahead recorded in the model (docs/training.md). The 10-human model falls short on 5
# humans (500 test cases, circle: SR 0.96, TO 0.04 — detours far from the crowd), so the issue
# asks for 5-human models. RL episodes: 0 here, as for the shipped 10-human model (no RL
# setting tried beats imitation yet); set rl.episodes to run the schedule's RL phase.
name: cam_rl_5h
model: cam_rl
scenario: circle
humans: 5
preset: paper
seed: 0
output_dir: models/runs
gamma: 0.9
batch_size: 100
memory_capacity: 100000
optimizer: sgd
momentum: 0.9
checkpoint_interval: 100
imitation:
  episodes: 3000
  epochs: 50
  learning_rate: 0.01
  safety_space: 0.15
train_sim:
  goal_first: true
rl:
  episodes: 0
  validation_cases: 300
  lookahead_value_after_terminal: false
  value_bound: true
  lookahead_collision_horizon: 1.5
