# camrl_nav parameters, every one at its default (the table in docs/ros.md documents them).
# Use:  camrl_nav --ros-args --params-file params/camrl_nav.yaml [-p name:=value ...]
# `/**/camrl_nav` applies to a node named camrl_nav in any namespace (e.g. -r __ns:=/robot1).
/**/camrl_nav:
  ros__parameters:
    # Policy: `learned` (model_path) or `orca` (no model).
    policy: learned
    model_path: models/cam_rl.safetensors
    # Tracker input: `tracked_humans` (topic humans) or `people` (topic people).
    input_format: tracked_humans

    # Timing, s. control_period is the training step Δt.
    control_period: 0.25
    # Lockstep with a simulator: decide once per humans + odom pair with equal stamps.
    tick_on_input: false
    input_timeout: 0.5
    # .inf keeps a goal that is sent once (RViz "2D Goal Pose").
    goal_timeout: 0.5

    # Robot and humans (m, m/s).
    max_humans: 20
    human_radius: 0.3
    robot_radius: 0.3
    v_pref: 1.0
    predict_humans: true
    max_human_speed: 5.0

    # Command limits.
    max_speed: 1.0
    max_accel: 2.0
    goal_tolerance: 0.3

    # Frames and outputs.
    enable_stamped_cmd_vel: false
    odom_frame: odom
    base_frame: base_link
    publish_markers: true
    diagnostics_period: 1.0
    use_sim_time: false
