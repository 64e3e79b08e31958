<!-- LA3DM's static node (bgkoctomap_static_node): occupancy from PCD scans
     <dir>/<prefix>_<i>.pcd. The original's launch referred to an executable
     it did not build; this one exists. -->
<launch>
  <arg name="method" default="la3dm_bgkoctomap"/>
  <arg name="dataset" default="sim_structured"/>
  <arg name="dir" default="$(find mlmap)/../shared/data/la3dm-sim/$(arg dataset)"/>
  <arg name="rviz" default="true"/>

  <node pkg="mlmap" type="bgkoctomap_static_node" name="la3dm_static" output="screen">
    <rosparam file="$(find mlmap)/config/methods/$(arg method).yaml" command="load"/>
    <rosparam file="$(find mlmap)/config/datasets/$(arg dataset).yaml" command="load"/>
    <param name="dir" value="$(arg dir)"/>
    <param name="prefix" value="$(arg dataset)"/>
    <param name="frame_id" value="map"/>
    <param name="topic" value="/occupied_cells_vis_array"/>
    <param name="topic2" value="/free_cells_vis_array"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find mlmap)/rviz/la3dm.rviz"/>
</launch>
