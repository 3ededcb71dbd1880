# Parameters of camrl_crowd_sim (table: src/ros/sim_params.rs; guide: docs/closed_loop.md).
# Use: camrl_crowd_sim --ros-args --params-file params/camrl_crowd_sim.yaml [-p name:=value ...]
# The key is the node's fully qualified name: /camrl_crowd_sim (change it with __ns/__node).
# Every value below is the default.
camrl_crowd_sim:
  ros__parameters:
    # The episodes: the same cases as `camrl eval` (test set: seeds 1000 + i).
    scenario: circle          # circle | square
    preset: paper             # paper | crowdnav
    humans: 10
    robot_visible: false      # humans react to the robot
    phase: test               # test | val | train
    first_case: 0
    episodes: 10
    # Stepping.
    lockstep: true            # one Δt per received cmd_vel: deterministic
    step_timeout: 10.0        # s (wall) to wait for a command before declaring the navigator dead
    resend_period: 0.25       # s (wall) between re-publications of an unanswered state
    startup_timeout: 30.0     # s (wall) to wait for a navigator; 0: do not wait
    episode_settle: 0.1       # s (wall) between a new episode's /clock + goal and its first state
    rate: 1.0                 # free-running only: simulated s per wall s
    # Frames and topics.
    odom_frame: odom
    base_frame: base_link
    enable_stamped_cmd_vel: false
    # Outputs (empty: none).
    report_policy: camrl_nav
    results_json: ""
    trajectory_png: ""
    record_bag: ""
