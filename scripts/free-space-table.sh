#!/usr/bin/env bash
# The free-space comparison of docs/benchmarks.md ("Dense free space"): every
# map against the synthetic world's exact truth (static and with moving
# objects) and against LA3DM's map.bt worlds, with ms per scan; then
# SemanticKITTI 08 without labels and the multilayer step.
# Usage: scripts/free-space-table.sh [OUT [PART...]]   (after cargo build --release;
# MLMAP names another mlmap binary)
# PART: synthetic, la3dm, kitti (default all). Prints one line per row; the
# JSON files stay in OUT (default out/free_space).
set -euo pipefail
cd "$(dirname "$0")/.."
M=${MLMAP:-target/release/mlmap}
O=${1:-out/free_space}
shift || true
PARTS=${*:-synthetic la3dm kitti}
want() { [[ " $PARTS " == *" $1 "* ]]; }
mkdir -p "$O"
OCC='layers=[{type: occupancy}]'
POINTS=config/methods/la3dm_bgkoctomap.yaml
DENSE=config/methods/occupancy_dense.yaml

# name method sets...  -> map, eval, bench (2 threads; dense also 1 thread)
row() {
  local world=$1 truth=$2 name=$3 method=$4; shift 4
  local ds="--method $method --dataset $world"
  $M run $ds "$@" --out "$O/${name}" > /dev/null
  $M --json eval occupancy --truth "$truth" --map "$O/${name}/map.mlmap" > "$O/${name}.eval.json"
  $M --json --threads 2 bench $ds "$@" > "$O/${name}.bench2.json"
  $M --json --threads 1 bench $ds "$@" > "$O/${name}.bench1.json"
  summary "$name" "$O/${name}.eval.json" "$O/${name}.bench2.json" "$O/${name}.bench1.json"
}

octomap_row() {
  local world=$1 truth=$2 name=$3
  $M --json octomap --method $POINTS --dataset "$world" --out "$O/${name}.bt" > "$O/${name}.run.json"
  $M --json eval occupancy --truth "$truth" --octomap "$O/${name}.bt" > "$O/${name}.eval.json"
  summary "$name" "$O/${name}.eval.json" "$O/${name}.run.json" ""
}

summary() {
  python3 - "$@" <<'PY'
import json, sys
name, ev, b2, b1 = sys.argv[1:5]
e = json.load(open(ev))
ms = json.load(open(b2))["per_scan_ms"]["median"]
# OctoMap rows: insertPointCloud, single-threaded; BKI rows: the whole insert, 2 and 1 threads.
timing = f"{ms:.1f} ms/scan (1 thr)" if not b1 else \
    f"{ms:.1f} ms/scan (2 thr) {json.load(open(b1))['per_scan_ms']['median']:.1f} (1 thr)"
g = e.get("ghost")
ghost = f"{g['cells']} of {g['swept_cells']}" if g else "-"
print(f"{name:28} cells {e['truth_cells']:>9}  occ P {e['occupied']['precision']:.3f} R {e['occupied']['recall']:.3f} "
      f"F1 {e['occupied']['f1']:.3f}  free P {e['free']['precision']:.3f} R {e['free']['recall']:.3f} F1 {e['free']['f1']:.3f}  "
      f"unknown {e['unknown_share']:.4f} ({e['unknown_share_occupied']:.3f}/{e['unknown_share_free']:.3f})  "
      f"ghost {ghost}  {timing}", flush=True)
PY
}

want synthetic && for W in synthetic synthetic_moving; do
  T=config/datasets/$W.yaml
  octomap_row "$T" "$T" "${W}_octomap"
  row "$T" "$T" "${W}_points_exact" $POINTS --set "$OCC" --set compat=exact
  row "$T" "$T" "${W}_points_la3dm" $POINTS --set "$OCC" --set compat=la3dm
  row "$T" "$T" "${W}_dense" $DENSE
done
want la3dm && for W in sim_structured sim_unstructured; do
  D=config/datasets/$W.yaml; T=../shared/data/la3dm-sim/$W/map.bt
  [ -f "$T" ] || { echo "$W: no $T, skipped"; continue; }
  octomap_row "$D" "$T" "${W}_octomap"
  row "$D" "$T" "${W}_points_exact" $POINTS --set compat=exact
  row "$D" "$T" "${W}_dense" $DENSE
done

# SemanticKITTI 08 read without labels: occupancy at 0.1 m, max_range 30.
K=config/datasets/semantickitti.yaml
if want kitti && [ -d ../shared/data/semantickitti/sequences/08 ]; then
  # The dataset file is S-BKI's (0.3 m, free_resolution 100): the occupancy settings are set here.
  KS=(--set input_label_prefix=none --set max_range=30 --set resolution=0.1 --set free_resolution=0.5)
  $M --json octomap --method $DENSE --dataset $K "${KS[@]}" --out "$O/kitti_octomap.bt" > "$O/kitti_octomap.run.json"
  for mode in points dense; do
    $M --json --threads 2 bench --method $DENSE --dataset $K "${KS[@]}" --set free_space=$mode > "$O/kitti_$mode.bench2.json"
  done
  python3 - "$O" <<'PY'
import json, sys
o = sys.argv[1]
med = lambda f: json.load(open(f))["per_scan_ms"]["median"]
print(f"kitti 08 label-free 0.1 m 30 m: OctoMap {med(o + '/kitti_octomap.run.json'):.0f} ms/scan (1 thr), "
      f"BKI points {med(o + '/kitti_points.bench2.json'):.0f}, BKI dense {med(o + '/kitti_dense.bench2.json'):.0f} ms/scan (2 thr)")
PY
  # The multilayer step with and without dense free space, and its semantic point query.
  ML=(--method config/methods/bgkoctomap.yaml --dataset config/datasets/semantickitti_multilayer.yaml)
  for mode in points dense; do
    $M --json --threads 2 bench "${ML[@]}" --set free_space=$mode > "$O/multilayer_$mode.bench2.json"
    $M --json eval points "${ML[@]}" --set free_space=$mode --max-range 15 > "$O/multilayer_$mode.points.json"
  done
  python3 - "$O" <<'PY'
import json, sys
o = sys.argv[1]
for mode in ["points", "dense"]:
    b = json.load(open(f"{o}/multilayer_{mode}.bench2.json"))
    p = json.load(open(f"{o}/multilayer_{mode}.points.json"))
    print(f"multilayer {mode}: {b['per_scan_ms']['median']:.1f} ms/scan (2 thr); point-query mIoU within 15 m: "
          f"final {p['final']['miou']:.2f}, input {p['input']['miou']:.2f}")
PY
fi
