# Source this file (`. scripts/ros-env.sh`) to use mlmap as the ROS package
# `mlmap`: `roslaunch mlmap mlmap_node.launch`. It puts the repository on
# ROS_PACKAGE_PATH and .build/ros (made by scripts/setup.sh: links to the
# release binaries) on CMAKE_PREFIX_PATH, where roslaunch looks for a
# package's executables. Defaults to a master on loopback.
_mlmap_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")/.." && pwd)"
export ROS_PACKAGE_PATH="$_mlmap_root${ROS_PACKAGE_PATH:+:$ROS_PACKAGE_PATH}"
export CMAKE_PREFIX_PATH="$_mlmap_root/.build/ros${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
export ROS_MASTER_URI="${ROS_MASTER_URI:-http://127.0.0.1:11311}" ROS_IP="${ROS_IP:-127.0.0.1}"
export ROS_HOME="${ROS_HOME:-$_mlmap_root/.build/ros-home}"
mkdir -p "$ROS_HOME"
unset _mlmap_root
