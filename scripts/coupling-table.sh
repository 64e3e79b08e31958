#!/usr/bin/env bash
# The semantic coupling's variants on the demo pipeline (docs/benchmarks.md,
# "Confidence-weighted coupling"): for each world seed, network (simulated on
# the LiDAR, or the committed ONNX model on the camera) and coupling, the mean
# IoU of single-frame segmentation, traversability mapping and semantic-
# traversability mapping, in reprojection and in voxels.
# Usage: scripts/coupling-table.sh OUT "SEEDS" [COUPLING...]   (after cargo build --release;
# MLMAP names another mlmap binary, NETS the networks: default "simulated network").
# COUPLING: sample, expected or confidence:FLOOR
# (default: sample expected confidence:0.5 confidence:0.7 confidence:0.9).
set -euo pipefail
cd "$(dirname "$0")/.."
M=${MLMAP:-target/release/mlmap}
O=${1:?OUT}
SEEDS=${2:?SEEDS}
shift 2
COUPLINGS=${*:-sample expected confidence:0.5 confidence:0.7 confidence:0.9}
mkdir -p "$O"
for seed in $SEEDS; do
  for net in ${NETS:-simulated network}; do
    model=(); [ "$net" = network ] && model=(--model models/mtl_tiny.onnx)
    for c in $COUPLINGS; do
      case $c in
        confidence:*) source="{source: semantic, layer: semantic, coupling: confidence, certainty_floor: ${c#confidence:}}" ;;
        *) source="{source: semantic, layer: semantic, coupling: $c}" ;;
      esac
      layers="layers=[{type: semantic}, {type: traversability, name: traversability, sources: [network]},
        {type: traversability, name: semantic_traversability, sources: [network, $source]},
        {type: gaussian, name: friction, field: friction, mu0: 0.5, lambda: 1.0, sigma2: 0.0025}]"
      name="$O/seed${seed}_${net}_${c/:/_}"
      $M --json demo --out "$name" --threads 2 "${model[@]}" --set synthetic.seed="$seed" --set "$layers" \
        > "$name.json" 2> "$name.log"
      python3 - "$name.json" "$seed" "$net" "$c" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
v = d["voxel"]
row = lambda r, k: f"{r[k]['mean_iou']:6.2f}"
print(f"seed {sys.argv[2]:>3} {sys.argv[3]:9} {sys.argv[4]:15} reprojection: segmentation {row(d, 'segmentation')} "
      f"traversability {row(d, 'traversability_mapping')} semantic-trav. {row(d, 'semantic_traversability_mapping')}  "
      f"voxels: {row(v, 'segmentation')} {row(v, 'traversability_mapping')} {row(v, 'semantic_traversability_mapping')}",
      flush=True)
PY
    done
  done
done
