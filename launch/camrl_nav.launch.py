"""Launch camrl_nav, the CAM-RL crowd navigation node, with the installed parameters and model.

    ros2 launch camrl camrl_nav.launch.py
    ros2 launch camrl camrl_nav.launch.py namespace:=robot1 cmd_vel:=/base/cmd_vel
    ros2 launch camrl camrl_nav.launch.py params_file:=/path/my_robot.yaml autostart:=false

Arguments (defaults in brackets): namespace [''], params_file [share/camrl/params/
camrl_nav.yaml], model_path [share/camrl/cam_rl.safetensors], use_sim_time [false],
autostart [true: active at once; false for nav2_lifecycle_manager, docs/ros.md "Lifecycle"],
cmd_vel [cmd_vel: where the commands go], log_level [info].

camrl_nav binds DDS to loopback unless ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET is set (as on a
robot whose base runs in another process on the same machine or network).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    share = FindPackageShare("camrl")
    args = [
        DeclareLaunchArgument("namespace", default_value="", description="Node namespace"),
        DeclareLaunchArgument(
            "params_file",
            default_value=PathJoinSubstitution([share, "params", "camrl_nav.yaml"]),
            description="Parameter file of camrl_nav",
        ),
        DeclareLaunchArgument(
            "model_path",
            default_value=PathJoinSubstitution([share, "cam_rl.safetensors"]),
            description="Trained model (policy: learned)",
        ),
        DeclareLaunchArgument("use_sim_time", default_value="false"),
        DeclareLaunchArgument("autostart", default_value="true"),
        DeclareLaunchArgument("cmd_vel", default_value="cmd_vel", description="cmd_vel topic"),
        DeclareLaunchArgument("log_level", default_value="info"),
    ]
    nav = Node(
        package="camrl",
        executable="camrl_nav",
        name="camrl_nav",
        namespace=LaunchConfiguration("namespace"),
        output="screen",
        parameters=[
            LaunchConfiguration("params_file"),
            {
                "model_path": LaunchConfiguration("model_path"),
                "use_sim_time": LaunchConfiguration("use_sim_time"),
                "autostart": LaunchConfiguration("autostart"),
            },
        ],
        remappings=[("cmd_vel", LaunchConfiguration("cmd_vel"))],
        arguments=["--ros-args", "--log-level", LaunchConfiguration("log_level")],
    )
    return LaunchDescription(args + [nav])
