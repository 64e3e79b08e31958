#!/usr/bin/env bash
# SHA-256 of the saved map for each benchmark configuration (the four rows of
# docs/benchmarks.md's speed table, multilayer under `compat: la3dm` too) and
# the synthetic multilayer world. Two builds make the same maps when their
# outputs are identical:
#   scripts/map-digests.sh old/mlmap > a.txt; scripts/map-digests.sh target/release/mlmap > b.txt; diff a.txt b.txt
# Needs ../shared/data (SemanticKITTI 08).
set -euo pipefail
cd "$(dirname "$0")/.."
M="${1:-target/release/mlmap}"
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT
KITTI="--dataset config/datasets/semantickitti.yaml"
run() {
  local name="$1"; shift
  "$M" --threads 2 run "$@" --out "$OUT/$name" >/dev/null
  echo "$name $(sha256sum "$OUT/$name/map.mlmap" | cut -d' ' -f1)"
}
run sbki_exact --method config/methods/semantic_bki.yaml $KITTI --set compat=exact
run sbki_la3dm --method config/methods/semantic_bki.yaml $KITTI --set compat=la3dm
run multilayermapping --method config/methods/bgkoctomap.yaml $KITTI \
  --set resolution=0.1 --set free_resolution=10 --set max_range=15 --set prior=0.001
run multilayer_exact --method config/methods/bgkoctomap.yaml --dataset config/datasets/semantickitti_multilayer.yaml
run multilayer_la3dm --method config/methods/bgkoctomap.yaml --dataset config/datasets/semantickitti_multilayer.yaml --set compat=la3dm
run synthetic_multilayer --method config/methods/multilayer.yaml --dataset config/datasets/synthetic.yaml
