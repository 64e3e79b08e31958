#!/usr/bin/env bash
# The whole test suite, set-up included: installs dependencies, starts a ROS
# master on loopback (Debian's roscore) unless one answers already, builds in
# release mode (the tests map real data), runs every crate's tests, then the
# training package's tests (Debian's PyTorch, onnxruntime from the venv).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh

export ROS_MASTER_URI="${ROS_MASTER_URI:-http://127.0.0.1:11311}" ROS_IP="${ROS_IP:-127.0.0.1}"
export ROS_HOME="${ROS_HOME:-$PWD/.build/ros-home}"
mkdir -p "$ROS_HOME"
if ! rosparam get /rosdistro >/dev/null 2>&1; then
  port="${ROS_MASTER_URI##*:}"
  roscore -p "${port%/}" >"$ROS_HOME/roscore.log" 2>&1 &
  ROSCORE=$!
  trap 'kill -INT $ROSCORE 2>/dev/null; wait $ROSCORE 2>/dev/null || true' EXIT
  for _ in $(seq 1 100); do rosparam get /rosdistro >/dev/null 2>&1 && break; sleep 0.2; done
  rosparam get /rosdistro >/dev/null || { echo "test: roscore did not start (see $ROS_HOME/roscore.log)" >&2; exit 1; }
fi

# Skipped tests (data, master, onnxruntime or octomap-tools missing) are
# counted from the log core::testing::skip appends to, and listed at the end.
export MLMAP_SKIP_LOG="$PWD/.build/skipped-tests.log"
# The mutation tests append one line per reader (cases read and refused, panics, hangs).
export MLMAP_FUZZ_LOG="$PWD/.build/fuzz-summary.log"
rm -f "$MLMAP_SKIP_LOG" "$MLMAP_FUZZ_LOG"
cargo test --release --workspace "$@"
.venv/bin/python -m pytest -q training
if [ -s "$MLMAP_FUZZ_LOG" ]; then
  echo "test: mutation tests (scripts/fuzz.sh runs them longer):"
  sort "$MLMAP_FUZZ_LOG" | sed 's/^/  /'
fi
if [ -s "$MLMAP_SKIP_LOG" ]; then
  echo "test: $(wc -l < "$MLMAP_SKIP_LOG") skips (set MLMAP_REQUIRE_DATA=1 to make a skip fail):"
  sort "$MLMAP_SKIP_LOG" | uniq -c | sed 's/^/  /'
else
  echo "test: no test skipped"
fi
