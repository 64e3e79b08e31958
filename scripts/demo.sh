#!/usr/bin/env bash
# The main job, set-up included: builds mlmap and maps the shared toy scans
# (BKISemanticMapping's annotated simulation), printing the map's table.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo build --release --quiet
./target/release/mlmap run --method config/methods/semantic_bki.yaml \
  --dataset config/datasets/sim_unstructured_annotated.yaml --out "${1:-demo_out}"
