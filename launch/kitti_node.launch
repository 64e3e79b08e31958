<!-- kitti_node: maps a KITTI odometry sequence from disk (SemanticKITTI layout). -->
<launch>
  <arg name="method" default="bgkoctomap"/>
  <arg name="dataset" default="semantickitti_multilayer"/>
  <arg name="dir" default="$(find mlmap)/../shared/data/semantickitti/sequences/08"/>
  <arg name="rviz" default="false"/>

  <node pkg="mlmap" type="kitti_node" name="kitti_node" output="screen">
    <rosparam file="$(find mlmap)/config/methods/$(arg method).yaml" command="load"/>
    <rosparam file="$(find mlmap)/config/datasets/$(arg dataset).yaml" command="load"/>
    <param name="dir" value="$(arg dir)"/>
    <param name="topic" value="/semantic_map"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find mlmap)/rviz/mlmap_odom.rviz"/>
</launch>
