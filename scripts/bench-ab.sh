#!/usr/bin/env bash
# Same-time A/B of two mlmap builds on the four benchmark configurations of
# docs/benchmarks.md: runs `mlmap bench` with 2 threads, alternating A and B,
# RUNS times each, and prints per configuration the median over runs of each
# run's median ms/scan (and the best run). This machine kind swings by up to
# ±50 % between hours, so only builds measured in the same call compare.
#   scripts/bench-ab.sh OLD/mlmap target/release/mlmap [RUNS]
# Needs ../shared/data (SemanticKITTI 08).
set -euo pipefail
cd "$(dirname "$0")/.."
A="$1" B="$2" RUNS="${3:-5}"
KITTI="--dataset config/datasets/semantickitti.yaml"
CONFIGS=(
  "sbki_exact|--method config/methods/semantic_bki.yaml $KITTI --set compat=exact"
  "sbki_la3dm|--method config/methods/semantic_bki.yaml $KITTI --set compat=la3dm"
  "multilayermapping|--method config/methods/bgkoctomap.yaml $KITTI --set resolution=0.1 --set free_resolution=10 --set max_range=15 --set prior=0.001"
  "multilayer|--method config/methods/bgkoctomap.yaml --dataset config/datasets/semantickitti_multilayer.yaml"
)
median_ms() { "$1" --threads 2 --json bench $2 | python3 -c 'import json,sys; print(json.load(sys.stdin)["per_scan_ms"]["median"])'; }
for entry in "${CONFIGS[@]}"; do
  name="${entry%%|*}" args="${entry#*|}"
  a=() b=()
  for _ in $(seq "$RUNS"); do
    a+=("$(median_ms "$A" "$args")")
    b+=("$(median_ms "$B" "$args")")
  done
  python3 - "$name" "${a[*]}" "${b[*]}" <<'EOF'
import statistics, sys
name, a, b = sys.argv[1], [float(x) for x in sys.argv[2].split()], [float(x) for x in sys.argv[3].split()]
print(f"{name:18} A median {statistics.median(a):6.1f} ms (best {min(a):5.1f})   B median {statistics.median(b):6.1f} ms (best {min(b):5.1f})   B/A {statistics.median(b) / statistics.median(a):.2f}")
EOF
done
