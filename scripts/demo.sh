#!/usr/bin/env bash
# The main job, set-up included: builds mlmap and runs the whole pipeline on
# the built-in synthetic world (`mlmap demo`), printing the paper's table and
# writing the map, metrics.json and PNG images into the given folder.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo build --release --quiet
./target/release/mlmap demo --out "${1:-demo_out}"
