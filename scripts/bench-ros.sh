#!/usr/bin/env bash
# Live throughput of mlmap_node, every marker topic subscribed (as RViz showing
# everything would): plays clouds with `mlmap play` and prints the node's
# `~stats` JSON (clouds received / mapped / dropped; insert, marker update and
# stamp-to-marker latency percentiles in ms).
#   scripts/bench-ros.sh kitti       SemanticKITTI 08 at 10 Hz, multilayer layers at 0.1 m
#   scripts/bench-ros.sh synthetic   a 1,000-scan synthetic drive at 10 Hz (markers_ms_first_100
#                                    vs markers_ms_last_100: does marker cost grow with the map?)
# Needs the release build (cargo build --release --workspace) and scripts/setup.sh.
# Starts a master on loopback unless one answers.
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/ros-env.sh
what="${1:-kitti}"
RATE="${RATE:-10}"
case "$what" in
  kitti) DATASET=config/datasets/semantickitti_08.yaml; SETS=() ;;
  synthetic) DATASET=config/datasets/synthetic.yaml
    SETS=(--set scan_num=1000 --set synthetic.scans=1000 --set "synthetic.size=[400.0, 48.0]") ;;
  *) echo "usage: $0 kitti|synthetic" >&2; exit 2 ;;
esac
METHOD=config/methods/multilayer.yaml

if ! rosparam get /rosdistro >/dev/null 2>&1; then
  roscore -p "${ROS_MASTER_URI##*:}" >"$ROS_HOME/bench-roscore.log" 2>&1 &
  ROSCORE=$!
  trap 'kill -INT $ROSCORE 2>/dev/null; wait $ROSCORE 2>/dev/null || true' EXIT
  for _ in $(seq 1 100); do rosparam get /rosdistro >/dev/null 2>&1 && break; sleep 0.2; done
fi

NODE=/bench_mlmap_node
rosparam delete "$NODE" 2>/dev/null || true
rosparam load "$METHOD" "$NODE"
rosparam load "$DATASET" "$NODE"
rosparam set "$NODE/sensor_frame" sensor
[ "$what" = synthetic ] && rosparam set "$NODE/scan_num" 1000
target/release/mlmap_node __name:=bench_mlmap_node cloud_in:=/bench/cloud >"$ROS_HOME/bench-node.log" 2>&1 &
MAPPER=$!
trap 'kill -INT $MAPPER 2>/dev/null; wait $MAPPER 2>/dev/null || true; [ -n "${ROSCORE:-}" ] && kill -INT $ROSCORE 2>/dev/null; true' EXIT
target/release/mlmap-play --method "$METHOD" --dataset "$DATASET" "${SETS[@]}" --topic /bench/cloud \
  --rate "$RATE" --subscribe-markers --stats "$NODE" __name:=bench_play 2>>"$ROS_HOME/bench-play.log" |
  tee -a "$ROS_HOME/bench-play.log" | grep '^{'
