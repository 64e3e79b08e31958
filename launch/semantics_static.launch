<!-- MultiLayerMapping's static node: maps PCD scans <dir>/<prefix>_<i>.pcd (world frame). -->
<launch>
  <arg name="method" default="semantic_bki"/>
  <arg name="dataset" default="sim_unstructured_annotated"/>
  <arg name="dir" default="$(find mlmap)/../shared/data/la3dm-sim/$(arg dataset)"/>
  <arg name="rviz" default="false"/>

  <node pkg="mlmap" type="bgkoctomap_semantics_node" name="la3dm_static" output="screen">
    <rosparam file="$(find mlmap)/config/methods/$(arg method).yaml" command="load"/>
    <rosparam file="$(find mlmap)/config/datasets/$(arg dataset).yaml" command="load"/>
    <param name="dir" value="$(arg dir)"/>
    <param name="prefix" value="$(arg dataset)"/>
    <param name="topic" value="/semantic_map"/>
    <param name="label_set" value="$(find mlmap)/config/labels/toy.yaml" if="$(eval dataset == 'sim_unstructured_annotated')"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find mlmap)/rviz/semantics_static.rviz"/>
</launch>
