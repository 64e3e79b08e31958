<!-- The general mapping node. One-line tries:
       roslaunch mlmap mlmap_node.launch play:=true rviz:=true          (SemanticKITTI 08 from disk)
       roslaunch mlmap mlmap_node.launch bag:=FILE cloud:=/points pose_topic:=/pose
     Clouds on `cloud` (PointCloud2 with x y z + label ...), TF from the map
     frame to the cloud's frame; with a bag, TF from its poses (pose_to_tf). -->
<launch>
  <arg name="method" default="bgkoctomap"/>
  <arg name="dataset" default="semantickitti_multilayer"/>
  <arg name="cloud" default="/cloud_in"/>
  <arg name="frame_id" default="map"/>
  <arg name="sensor_frame" default=""/>
  <arg name="rviz" default="false"/>
  <arg name="play" default="false"/>
  <arg name="rate" default="2"/>
  <arg name="bag" default=""/>
  <arg name="pose_topic" default="/robot_pose"/>

  <param name="/use_sim_time" value="true" if="$(eval bag != '')"/>
  <node pkg="mlmap" type="mlmap_node" name="mlmap_node" output="screen">
    <rosparam file="$(find mlmap)/config/methods/$(arg method).yaml" command="load"/>
    <rosparam file="$(find mlmap)/config/datasets/$(arg dataset).yaml" command="load"/>
    <param name="topic" value="/semantic_map"/>
    <param name="frame_id" value="$(arg frame_id)"/>
    <param name="sensor_frame" value="sensor" if="$(eval play or bag != '')"/>
    <param name="sensor_frame" value="$(arg sensor_frame)" unless="$(eval play or bag != '')"/>
    <param name="tf_tolerance" value="0.2" if="$(eval bag != '')"/>
    <remap from="cloud_in" to="$(arg cloud)"/>
  </node>

  <node if="$(arg play)" pkg="mlmap" type="mlmap-play" name="mlmap_play" output="screen"
        args="--method $(find mlmap)/config/methods/$(arg method).yaml --dataset $(find mlmap)/config/datasets/$(arg dataset).yaml --topic $(arg cloud) --frame $(arg frame_id) --rate $(arg rate)"/>

  <group if="$(eval bag != '')">
    <node pkg="mlmap" type="pose_to_tf" name="pose_to_tf">
      <remap from="pose" to="$(arg pose_topic)"/>
      <param name="child_frame" value="sensor"/>
    </node>
    <node pkg="rosbag" type="play" name="rosbag_play" args="--clock -d 2 $(arg bag)"/>
  </group>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find mlmap)/rviz/mlmap.rviz"/>
</launch>
