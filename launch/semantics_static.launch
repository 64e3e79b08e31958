<!-- MultiLayerMapping's static node, with the original's arguments: maps PCD
     scans <dir>/<prefix>_<i>.pcd (world frame) with the layers of the original
     (semantics, traversability, semantic traversability). The original's
     data folder is the package's data/; here it defaults to the shared data
     beside the checkout (set data:= or dir:=). Parameters given here come after
     the YAML files, so dir and prefix win over a dataset file's. -->
<launch>
  <arg name="method" default="bgkoctomap"/>
  <arg name="dataset" default="sim_unstructured_annotated"/>
  <arg name="data" default="$(find mlmap)/../shared/data/la3dm-sim"/>
  <arg name="dir" default="$(arg data)/$(arg dataset)"/>
  <arg name="prefix" default="$(arg dataset)"/>
  <arg name="method_config" default="$(find mlmap)/config/methods"/>
  <arg name="data_config" default="$(find mlmap)/config/datasets/"/>
  <arg name="rviz" default="false"/>

  <node pkg="mlmap" type="$(arg method)_semantics_node" name="la3dm_static" output="screen">
    <rosparam file="$(arg method_config)/$(arg method).yaml" command="load"/>
    <rosparam file="$(arg data_config)/$(arg dataset).yaml" command="load"/>
    <param name="dir" value="$(arg dir)"/>
    <param name="prefix" value="$(arg prefix)"/>
    <param name="label_set" value="$(find mlmap)/config/labels/toy.yaml" if="$(eval dataset == 'sim_unstructured_annotated')"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find mlmap)/rviz/semantics_static.rviz"/>
</launch>
