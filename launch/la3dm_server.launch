<!-- The LA3DM occupancy server. One-line try with LA3DM's simulated bag:
       roslaunch mlmap la3dm_server.launch bag:=$(pwd)/../shared/data/la3dm-sim/sim_structured/sim_structured.bag
     The bag's clouds (`cloud`, remapped to the server's /velodyne_points) are
     in /map; its poses (`pose_topic`) become TF map -> velodyne for the sensor origin. -->
<launch>
  <arg name="method" default="la3dm_bgkoctomap"/>
  <arg name="dataset" default="sim_structured"/>
  <arg name="cloud" default="/selected_pc2_map"/>
  <arg name="pose_topic" default="/robot_pose"/>
  <arg name="bag" default=""/>
  <arg name="rviz" default="true"/>

  <param name="/use_sim_time" value="true"/>
  <node pkg="mlmap" type="la3dm_server" name="la3dm_server" output="screen">
    <rosparam file="$(find mlmap)/config/methods/$(arg method).yaml" command="load"/>
    <rosparam file="$(find mlmap)/config/datasets/$(arg dataset).yaml" command="load"/>
    <param name="frame_id" value="/map"/>
    <param name="sensor_frame" value="velodyne" if="$(eval bag != '')"/>
    <param name="tf_tolerance" value="0.2"/>
    <remap from="/velodyne_points" to="$(arg cloud)"/>
  </node>

  <group if="$(eval bag != '')">
    <node pkg="mlmap" type="pose_to_tf" name="pose_to_tf">
      <remap from="pose" to="$(arg pose_topic)"/>
      <param name="child_frame" value="velodyne"/>
    </node>
    <node pkg="rosbag" type="play" name="rosbag_play" args="--clock -d 2 $(arg bag)"/>
  </group>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find mlmap)/rviz/la3dm.rviz"/>
</launch>
