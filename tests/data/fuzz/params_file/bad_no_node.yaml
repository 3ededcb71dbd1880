ros__parameters:
  max_speed: 1.0
