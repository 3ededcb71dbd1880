cmake_minimum_required(VERSION 3.8)
project(camrl_msgs)

# The interfaces of the camrl nodes. The camrl Rust crate mirrors these types by hand
# (src/ros/msgs/camrl_msgs.rs) and includes the .msg files below as its definitions.

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TrackedHuman.msg"
  "msg/TrackedHumanArray.msg"
  DEPENDENCIES geometry_msgs std_msgs
)

ament_export_dependencies(rosidl_default_runtime)

ament_package()
