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
    # .inf: a goal sent once (RViz "2D Goal Pose") stays valid until reached or replaced;
    # a finite value (s) for planners that re-publish their goal.
    goal_timeout: .inf

    # Robot and humans (m, m/s).
    max_humans: 20
    human_radius: 0.3
    robot_radius: 0.3
    v_pref: 1.0
    predict_humans: true
    # Bad tracks (faster than max_human_speed, NaN, …) are dropped and counted.
    max_human_speed: 5.0
    min_track_confidence: 0.0
    drop_occluded_tracks: false

    # Command limits.
    max_speed: 1.0
    max_accel: 2.0
    goal_tolerance: 0.3

    # Frames and outputs.
    enable_stamped_cmd_vel: false
    odom_frame: odom
    base_frame: base_link
    # Humans and goals in other frames go through /tf; a transform older than this stops.
    transform_tolerance: 0.2
    publish_markers: true
    diagnostics_period: 1.0
    # Managed node: false starts unconfigured (no cmd_vel until configure + activate, as
    # nav2_lifecycle_manager does it; set its bond_timeout: 0.0).
    autostart: true
    # The nav2_msgs/NavigateToPose action server on navigate_to_pose; false (or a remap) when
    # Nav2's bt_navigator serves the same name.
    navigate_to_pose: true
    use_sim_time: false
