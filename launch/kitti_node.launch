<!-- kitti_node: maps a KITTI sequence from disk. Default: MultiLayerMapping's camera
     layout with the kitti_15 settings (set dir:=); dataset:=semantickitti_multilayer
     maps the shared SemanticKITTI LiDAR sequence instead. -->
<launch>
  <arg name="method" default="bgkoctomap"/>
  <arg name="dataset" default="kitti_15"/>
  <arg name="dir"/>
  <arg name="rviz" default="false"/>

  <node pkg="mlmap" type="kitti_node" name="kitti_node" output="screen">
    <rosparam file="$(find mlmap)/config/methods/$(arg method).yaml" command="load"/>
    <rosparam file="$(find mlmap)/config/datasets/$(arg dataset).yaml" command="load"/>
    <param name="dir" value="$(arg dir)"/>
    <param name="topic" value="/semantic_map"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find mlmap)/rviz/mlmap_odom.rviz"/>
</launch>
