<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!-- The colcon package of camrl (build type ament_cargo: colcon-ros-cargo + cargo-ament-build).
     It installs camrl_nav, camrl_crowd_sim and the camrl CLI under lib/camrl/, and params/,
     launch/ and the shipped models under share/camrl/ (Cargo.toml [package.metadata.ros]).
     How to build it into a workspace: docs/ros.md, "colcon package and launch files". -->
<package format="3">
  <name>camrl</name>
  <version>0.1.0</version>
  <description>CAM-RL crowd-aware navigation: a value network over tracked humans that commands a
    holonomic base (camrl_nav), a simulated crowd for closed-loop tests (camrl_crowd_sim), and the
    camrl CLI that trains and evaluates the networks.</description>
  <maintainer email="camrl@example.org">camrl developers</maintainer>
  <license>Apache-2.0</license>

  <!-- The nodes speak DDS through ros2-client (no rclcpp/rclrs): no ROS package is needed to
       build. Messages are mirrored in Rust (msg/ and src/ros/msgs/); the message packages are
       listed so that ros2 topic / RViz on the robot can decode what the nodes publish. -->
  <exec_depend>camrl_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>nav2_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <export>
    <build_type>ament_cargo</build_type>
  </export>
</package>
