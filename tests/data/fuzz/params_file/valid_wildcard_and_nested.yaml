/**:
  ros__parameters:
    use_sim_time: false
/camrl_nav:
  ros__parameters:
    max_speed: 0.8
    policy: orca
