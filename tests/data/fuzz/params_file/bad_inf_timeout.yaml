camrl_nav:
  ros__parameters:
    input_timeout: .inf
