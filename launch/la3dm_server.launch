<!-- The LA3DM occupancy server, with the original's flow and arguments: the
     identity static TFs odom -> map and base_link -> velodyne, /use_sim_time,
     node type $(arg method)_server, parameters from $(arg method)_large_map.yaml.
     Then play a bag with its clock (rosbag play's clock option), its cloud topic
     remapped to /velodyne_points; docs/ros.md has the commands.
     mlmap adds: pose_to_tf turns a bag's poses (pose_topic) into TF map -> base_link, so each
     cloud takes its sensor origin from them (sensor_frame velodyne); cloud:= remaps the input;
     bag:= plays a bag from here; dataset:= loads a dataset file after the method file. -->
<launch>
  <node pkg="mlmap" type="static_tf" name="static_transform_publisher" args="0 0 0 0 0 0 odom map 50"/>
  <node pkg="mlmap" type="static_tf" name="static_transform_publisher2" args="0 0 0 0 0 0 base_link velodyne 50"/>

  <param name="/use_sim_time" value="true"/>

  <arg name="method" default="bgkoctomap"/>
  <arg name="method_config" default="$(find mlmap)/config/methods"/>
  <arg name="dataset" default=""/>
  <arg name="cloud" default="/velodyne_points"/>
  <arg name="pose_topic" default="/robot_pose"/>
  <arg name="bag" default=""/>
  <arg name="rviz" default="false"/>

  <node pkg="mlmap" type="$(arg method)_server" name="la3dm_server" output="screen">
    <rosparam file="$(arg method_config)/$(arg method)_large_map.yaml" command="load"/>
    <rosparam if="$(eval dataset != '')" file="$(find mlmap)/config/datasets/$(arg dataset).yaml" command="load"/>
    <param name="sensor_frame" value="velodyne"/>
    <param name="tf_tolerance" value="0.2"/>
    <remap from="/velodyne_points" to="$(arg cloud)"/>
  </node>

  <node pkg="mlmap" type="pose_to_tf" name="pose_to_tf">
    <remap from="pose" to="$(arg pose_topic)"/>
    <param name="child_frame" value="base_link"/>
  </node>

  <node if="$(eval bag != '')" pkg="rosbag" type="play" name="rosbag_play" args="--clock -d 2 $(arg bag)">
    <remap from="/selected_pc2_map" to="$(arg cloud)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find mlmap)/rviz/la3dm.rviz"/>
</launch>
