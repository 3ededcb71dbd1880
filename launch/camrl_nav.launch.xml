<!-- camrl_nav with the installed parameters and model (the XML twin of camrl_nav.launch.py).
     ros2 launch camrl camrl_nav.launch.xml namespace:=robot1 cmd_vel:=/base/cmd_vel -->
<launch>
  <arg name="namespace" default=""/>
  <arg name="params_file" default="$(find-pkg-share camrl)/params/camrl_nav.yaml"/>
  <arg name="model_path" default="$(find-pkg-share camrl)/cam_rl.safetensors"/>
  <arg name="use_sim_time" default="false"/>
  <arg name="autostart" default="true"/>
  <arg name="cmd_vel" default="cmd_vel"/>
  <node pkg="camrl" exec="camrl_nav" name="camrl_nav" namespace="$(var namespace)" output="screen">
    <param from="$(var params_file)"/>
    <param name="model_path" value="$(var model_path)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
    <param name="autostart" value="$(var autostart)"/>
    <remap from="cmd_vel" to="$(var cmd_vel)"/>
  </node>
</launch>
