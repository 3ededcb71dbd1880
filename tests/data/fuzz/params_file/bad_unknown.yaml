camrl_nav:
  ros__parameters:
    max_sped: 1.0
