<!-- tartanair_node: maps a TartanAir trajectory from disk; labels from label
     folders (semantic_img_folder, traversability_img_folder) or from the
     segmentation network (`model`). Default: the two shared frames with the
     committed network. -->
<launch>
  <arg name="method" default="multilayer"/>
  <arg name="dataset" default="tartanair"/>
  <arg name="dir" default="$(find mlmap)/../shared/data/tartanair"/>
  <arg name="model" default="$(find mlmap)/models/mtl_tiny.onnx"/>
  <arg name="rviz" default="false"/>

  <node pkg="mlmap" type="tartanair_node" name="tartanair_node" output="screen">
    <rosparam file="$(find mlmap)/config/methods/$(arg method).yaml" command="load"/>
    <rosparam file="$(find mlmap)/config/datasets/$(arg dataset).yaml" command="load"/>
    <param name="dir" value="$(arg dir)"/>
    <param name="model" value="$(arg model)"/>
    <param name="num_class" value="14"/>
    <!-- The committed network labels the synthetic world's 14 classes. -->
    <param name="label_set" value="synthetic"/>
    <param name="topic" value="/semantic_map"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find mlmap)/rviz/mlmap_odom.rviz"/>
</launch>
