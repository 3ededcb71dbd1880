camrl_nav:
  ros__parameters:
    max_speed: .nan
