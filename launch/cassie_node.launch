<!-- cassie_node: live labelled clouds (/labeled_pointcloud, /labeled_pointcloud_traversability,
     sensor_msgs/PointCloud with the label in channels[0]) placed with TF into static_frame. -->
<launch>
  <arg name="method" default="bgkoctomap"/>
  <arg name="dataset" default="cassie"/>
  <arg name="static_frame" default="/odom"/>
  <arg name="rviz" default="false"/>

  <node pkg="mlmap" type="cassie_node" name="cassie_node" output="screen">
    <rosparam file="$(find mlmap)/config/methods/$(arg method).yaml" command="load"/>
    <rosparam file="$(find mlmap)/config/datasets/$(arg dataset).yaml" command="load"/>
    <param name="static_frame" value="$(arg static_frame)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find mlmap)/rviz/mlmap_odom.rviz"/>
</launch>
