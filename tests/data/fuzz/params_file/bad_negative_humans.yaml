camrl_nav:
  ros__parameters:
    max_humans: -1
