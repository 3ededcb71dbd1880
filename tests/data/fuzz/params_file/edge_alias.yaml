a: &a [1, 2]
camrl_nav:
  ros__parameters:
    odom_frame: odom
    x: *a
