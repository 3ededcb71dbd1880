camrl_nav:
  ros__parameters:
    max_humans: 99999999999999999999
