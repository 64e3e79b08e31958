#!/usr/bin/env bash
# Installs what mlmap needs to build and test on Debian 12 (bookworm): a C/C++
# compiler (the cxx OctoMap bridge, the bag reader's bzip2/lz4);
# liboctomap (the OctoMap bridge) and octomap-tools (its interop tests);
# Debian's PyTorch and ONNX for the training package, and onnxruntime from
# PyPI in a project venv (.venv, which also sees Debian's torch).
# Safe to run again: what is already present is skipped.
set -euo pipefail
cd "$(dirname "$0")/.."

APT_PACKAGES=(pkg-config g++ liboctomap-dev octomap-tools
  python3-torch python3-onnx python3-pytest python3-numpy python3-venv python3-pil
  ros-core rosbash ros-std-msgs ros-sensor-msgs ros-geometry-msgs ros-visualization-msgs
  ros-tf2-msgs ros-std-srvs python3-std-msgs python3-sensor-msgs python3-geometry-msgs
  python3-visualization-msgs python3-tf2-msgs python3-std-srvs
  libsensor-msgs-dev libvisualization-msgs-dev libtf2-msgs-dev libstd-srvs-dev
  rviz xvfb xauth imagemagick libgl1-mesa-dri)
# Debian's message packages the nodes are generated from (rosrust reads ROSRUST_MSG_PATH,
# which .cargo/config.toml points at .build/rosmsg: symlinks, never copies).
ROS_MSG_PACKAGES=(std_msgs sensor_msgs geometry_msgs visualization_msgs tf2_msgs actionlib_msgs std_srvs)
ONNXRUNTIME=onnxruntime==1.32.0

missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

if ! .venv/bin/python -c "import onnxruntime, torch" >/dev/null 2>&1; then
  echo "setup: creating .venv with $ONNXRUNTIME"
  /usr/bin/python3 -m venv --system-site-packages .venv
  .venv/bin/pip install -q "$ONNXRUNTIME"
fi

mkdir -p .build/rosmsg
for p in "${ROS_MSG_PACKAGES[@]}"; do
  [ -d "/usr/share/$p/msg" ] || [ -d "/usr/share/$p/srv" ] || { echo "setup: /usr/share/$p is missing" >&2; exit 1; }
  ln -sfn "/usr/share/$p" ".build/rosmsg/$p"
done
# Message packages Debian lacks, defined in the repository (relative links, so the
# checkout can move).
REPO_MSG_PACKAGES=(octomap_msgs)
for p in "${REPO_MSG_PACKAGES[@]}"; do
  ln -sfn "../../nodes/msg/$p" ".build/rosmsg/$p"
done

# A catkin-style prefix whose lib/mlmap/ links to the node binaries, so that
# roslaunch finds them (scripts/ros-env.sh puts it on CMAKE_PREFIX_PATH).
ROS_NODES=(mlmap_node cassie_node la3dm_server bgkoctomap_server bgkoctomap_static_node pose_to_tf static_tf
  mlmap-play kitti_node tartanair_node bgkoctomap_semantics_node)
mkdir -p .build/ros/lib/mlmap
touch .build/ros/.catkin
for b in "${ROS_NODES[@]}"; do
  ln -sfn "../../../../target/release/$b" ".build/ros/lib/mlmap/$b"
done
