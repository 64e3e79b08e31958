<?xml version="1.0"?>
<package format="2">
  <name>mlmap</name>
  <version>0.1.0</version>
  <description>
    Multilayer Bayesian kernel inference mapping (semantics, occupancy,
    traversability, Gaussian fields) in Rust: ROS 1 nodes that replace the
    MultiLayerMapping / LA3DM mappers. Built with cargo, not catkin; see README.md.
  </description>
  <maintainer email="mlmap@users.noreply.github.com">mlmap developers</maintainer>
  <license>MIT</license>
  <buildtool_depend>cargo</buildtool_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>rviz</exec_depend>
</package>
