"""The closed loop on ROS 2: camrl_crowd_sim (the paper's crowd, lockstep on sim time) drives
camrl_nav (the shipped CAM-RL model), with RViz showing the robot, the humans by attention and
the goal. What scripts/demo.sh runs, as a launch file.

    ros2 launch camrl camrl_sim.launch.py
    ros2 launch camrl camrl_sim.launch.py humans:=5 scenario:=square episodes:=20 rviz:=false

Arguments: scenario [circle], humans [10], episodes [10], first_case [0], model_path
[share/camrl/cam_rl.safetensors], results_json [camrl_sim_report.json, in the working
directory], rviz [true].

Both nodes bind DDS to loopback unless ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET is set; RViz is
an rclcpp node and follows the same variable (Jazzy), so export
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST to keep the whole loop on this machine.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, RegisterEventHandler
from launch.conditions import IfCondition
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    share = FindPackageShare("camrl")
    arg = LaunchConfiguration
    args = [
        DeclareLaunchArgument("scenario", default_value="circle", choices=["circle", "square"]),
        DeclareLaunchArgument("humans", default_value="10"),
        DeclareLaunchArgument("episodes", default_value="10"),
        DeclareLaunchArgument("first_case", default_value="0"),
        DeclareLaunchArgument(
            "model_path",
            default_value=PathJoinSubstitution([share, "cam_rl.safetensors"]),
        ),
        DeclareLaunchArgument("results_json", default_value="camrl_sim_report.json"),
        DeclareLaunchArgument("rviz", default_value="true"),
    ]
    nav = Node(
        package="camrl",
        executable="camrl_nav",
        name="camrl_nav",
        output="screen",
        parameters=[
            PathJoinSubstitution([share, "params", "camrl_nav.yaml"]),
            {
                "model_path": arg("model_path"),
                "tick_on_input": True,
                "use_sim_time": True,
            },
        ],
    )
    sim = Node(
        package="camrl",
        executable="camrl_crowd_sim",
        name="camrl_crowd_sim",
        output="screen",
        parameters=[
            PathJoinSubstitution([share, "params", "camrl_crowd_sim.yaml"]),
            {
                "scenario": arg("scenario"),
                "humans": arg("humans"),
                "episodes": arg("episodes"),
                "first_case": arg("first_case"),
                "lockstep": True,
                "report_policy": "cam_rl",
                "results_json": arg("results_json"),
            },
        ],
    )
    rviz = Node(
        package="rviz2",
        executable="rviz2",
        arguments=["-d", PathJoinSubstitution([share, "params", "camrl.rviz"])],
        condition=IfCondition(arg("rviz")),
        parameters=[{"use_sim_time": True}],
    )
    # The simulator ends after its episodes: end the launch with it.
    done = RegisterEventHandler(
        OnProcessExit(target_action=sim, on_exit=[EmitEvent(event=Shutdown(reason="episodes done"))])
    )
    return LaunchDescription(args + [nav, sim, rviz, done])
