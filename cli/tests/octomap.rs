//! OctoMap interop end to end: `.bt` / `.ot` / PLY / PNG exports of maps of the
//! built-in synthetic world, read by Debian's octomap-tools; `.bt` round trip;
//! the OctoMap baseline; and `mlmap eval occupancy` against the la3dm
//! simulations' `map.bt` (the only test that needs the shared data).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use mlmap::core::{CellState, Map};
use mlmap_io::import::TruthMap;
use octomap_bridge::{AnyTree, OcTree};
use serde_json::Value;

fn data() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/la3dm-sim");
    if d.join("sim_structured/map.bt").is_file() {
        Some(d)
    } else {
        mlmap::core::testing::skip(&format!("shared data not found at {}", d.display()));
        None
    }
}

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(p)
}

fn mlmap(args: &[&str]) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_mlmap")).args(args).output().expect("run mlmap");
    assert!(
        out.status.success(),
        "mlmap {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn mlmap_json(args: &[&str]) -> Value {
    let mut a = vec!["--json"];
    a.extend_from_slice(args);
    let out = mlmap(&a);
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

fn tool(name: &str) -> bool {
    let found =
        Command::new("sh").arg("-c").arg(format!("command -v {name}")).output().is_ok_and(|o| o.status.success());
    if !found {
        mlmap::core::testing::skip(&format!("the {name} check: octomap-tools is not installed"));
    }
    found
}

/// `--set` overrides for a small exact-compat map of the synthetic world: two scans,
/// mapped to 10 m (its LiDAR sees 35 m), keep it fast.
const SMALL_SYNTHETIC: &[&str] = &["compat=exact", "scan_num=2", "max_range=10"];

/// Maps `config/datasets/{dataset}.yaml` with the LA3DM occupancy method and the
/// `--set` style overrides `sets` (the library, like `mlmap run`) and saves it.
fn occupancy_map(dataset: &str, sets: &[&str], dir: &Path) -> (Map, PathBuf) {
    let cfg = mlmap::config::load(
        Some(&repo("config/methods/la3dm_bgkoctomap.yaml")),
        Some(&repo(&format!("config/datasets/{dataset}.yaml"))),
        &sets.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
    )
    .unwrap();
    let mut map = mlmap::setup::new_map(&cfg).unwrap();
    let scans = mlmap::dataset::open(&cfg).unwrap();
    for i in 0..scans.len() {
        map.insert(&scans.scan(i).unwrap()).unwrap();
    }
    let path = dir.join(format!("{dataset}.mlmap"));
    mlmap::setup::save_map(&map, &path).unwrap();
    (map, path)
}

/// The map's FREE / OCCUPIED cells of a layer, by cell index.
fn states(map: &Map, layer: &str) -> HashMap<[i32; 3], bool> {
    let (l, g) = map.layer(layer).unwrap();
    mlmap_io::export::known_cells(map, l, g)
        .into_iter()
        .filter_map(|(c, v)| match v.state {
            CellState::Occupied => Some((c.0, true)),
            CellState::Free => Some((c.0, false)),
            _ => None,
        })
        .collect()
}

#[test]
fn the_mlmap_and_octomap_lattices_coincide() {
    let geo = mlmap::core::Geometry::new(0.1, 3).unwrap();
    for x in [-3.21, -0.25, -0.05, -1e-9, 0.0, 0.04999, 0.05, 0.1, 0.35, 12.3456, 250.0] {
        let p = [x, -x * 0.5, x + 0.03];
        let mut tree = OcTree::new(0.1).unwrap();
        tree.set_node_log_odds(p[0], p[1], p[2], 1.0).unwrap();
        let leaves = tree.leaves().unwrap();
        assert_eq!(leaves.len(), 1);
        let c = geo.cell_center(geo.cell_of(p).unwrap());
        for (a, b) in [(leaves[0].x, c[0]), (leaves[0].y, c[1]), (leaves[0].z, c[2])] {
            assert!((a - b).abs() < 1e-4, "point {p:?}: OctoMap voxel centre {a} vs mlmap cell centre {b}");
        }
        // And the voxel is found from the mlmap cell centre.
        assert!(tree.search(c[0], c[1], c[2]).is_some());
    }
}

#[test]
fn bt_and_ot_exports_are_read_by_octomap_tools_and_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let (map, path) = occupancy_map("synthetic", SMALL_SYNTHETIC, dir.path());
    let m = path.to_str().unwrap();
    let bt = dir.path().join("occ.bt");
    let ot = dir.path().join("occ.ot");
    let r = mlmap_json(&["export", m, "--format", "bt", "--out", bt.to_str().unwrap()]);
    assert_eq!(r["layer"], "occupancy");
    mlmap(&["export", m, "--format", "ot", "--out", ot.to_str().unwrap()]);

    // .bt round trip: every FREE / OCCUPIED cell comes back with its state, nothing else.
    let expected = states(&map, "occupancy");
    assert!(expected.values().any(|&o| o) && expected.values().any(|&o| !o));
    let truth = TruthMap::read(&bt).unwrap();
    assert_eq!(truth.resolution, 0.1);
    let got: HashMap<[i32; 3], bool> = truth.cells.iter().copied().collect();
    assert_eq!(got.len(), expected.len());
    assert_eq!(got, expected);
    assert_eq!(r["items"].as_u64().unwrap() as usize, expected.len());
    // The .ot keeps the log-odds: each leaf's probability is the clamped posterior's.
    let AnyTree::OcTree(full) = AnyTree::read(&ot).unwrap() else { panic!("an OcTree") };
    let (l, g) = map.layer("occupancy").unwrap();
    let geo = map.geometry();
    for leaf in full.leaves().unwrap().iter().step_by(97) {
        let cell = geo.cell_of([leaf.x, leaf.y, leaf.z]).unwrap();
        let (b, i) = geo.locate(cell);
        let v = l.value(g.cell(b.key(), i).as_deref());
        let (occupied, lo) = mlmap_io::export::occupancy_call(l, &v).unwrap();
        assert_eq!(leaf.log_odds, lo);
        assert_eq!(leaf.occupancy() > 0.5, occupied);
    }

    if tool("convert_octree") {
        for f in [&bt, &ot] {
            let o = Command::new("convert_octree").arg(f).arg(dir.path().join("converted.ot")).output().unwrap();
            assert!(o.status.success(), "convert_octree {}: {}", f.display(), String::from_utf8_lossy(&o.stderr));
        }
        let rt = dir.path().join("round_trip.ot");
        let o = Command::new("convert_octree").arg(&ot).arg(&rt).output().unwrap();
        assert!(o.status.success());
        if tool("compare_octrees") {
            let o = Command::new("compare_octrees").arg(&ot).arg(&rt).output().unwrap();
            assert!(o.status.success());
            let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
            assert!(text.lines().any(|l| l.trim() == "KLD: 0"), "compare_octrees said:\n{text}");
        }
    }
}

#[test]
fn semantic_colour_octree_keeps_the_palette_colours() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sem");
    mlmap(&[
        "run",
        "--method",
        repo("config/methods/semantic_bki.yaml").to_str().unwrap(),
        "--dataset",
        repo("config/datasets/synthetic.yaml").to_str().unwrap(),
        "--set",
        "scan_num=2",
        "--set",
        "max_range=10",
        "--out",
        out.to_str().unwrap(),
    ]);
    let m = out.join("map.mlmap");
    let ot = dir.path().join("sem.ot");
    // A label set that is neither built in nor a file, or has fewer classes than the layer, is refused.
    let toy = repo("config/labels/toy.yaml");
    for (labels, why) in
        [("nosuch", "label set `nosuch` not found"), (toy.to_str().unwrap(), "has 4 classes, layer `semantic` has 14")]
    {
        let refused = Command::new(env!("CARGO_BIN_EXE_mlmap"))
            .args(["export", m.to_str().unwrap(), "--format", "ot", "--labels", labels, "--out", ot.to_str().unwrap()])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&refused.stderr);
        assert!(!refused.status.success() && err.contains(why), "--labels {labels}: {err}");
    }

    let map = mlmap::setup::load_map(&m).unwrap();
    let (l, g) = map.layer("semantic").unwrap();
    let known = mlmap_io::export::known_cells(&map, l, g);
    let by_cell: HashMap<[i32; 3], u32> = known.iter().map(|(c, v)| (c.0, v.class.unwrap())).collect();
    let geo = map.geometry();
    // The layer's class names are the synthetic label set's, so its palette is found
    // without --labels; an explicit --labels (NCLT's, also 14 classes) replaces it.
    for (labels, palette) in [(None, "synthetic"), (Some("nclt"), "nclt")] {
        let mut args = vec!["export", m.to_str().unwrap(), "--format", "ot", "--out", ot.to_str().unwrap()];
        args.extend(labels.iter().flat_map(|l| ["--labels", l]));
        let r = mlmap_json(&args);
        assert_eq!(r["palette"], palette);
        assert_eq!(r["field"], "class");

        let colours = mlmap_datasets_palette(palette);
        let AnyTree::ColorOcTree(tree) = AnyTree::read(&ot).unwrap() else { panic!("a ColorOcTree") };
        let leaves = tree.leaves().unwrap();
        assert_eq!(leaves.len(), known.len());
        let mut classes = std::collections::BTreeSet::new();
        for leaf in &leaves {
            let class = by_cell[&geo.cell_of([leaf.x, leaf.y, leaf.z]).unwrap().0];
            classes.insert(class);
            assert_eq!(leaf.color, Some(colours[class as usize]), "{palette} class {class}");
            assert_eq!(leaf.occupancy() > 0.5, class != 0);
        }
        assert!(classes.len() >= 3, "classes seen: {classes:?}");
    }
    if tool("convert_octree") {
        let o = Command::new("convert_octree").arg(&ot).arg(dir.path().join("c.ot")).output().unwrap();
        assert!(o.status.success());
    }
}

fn mlmap_datasets_palette(name: &str) -> Vec<[u8; 3]> {
    let set = mlmap::datasets::LabelSet::from_file(repo(&format!("config/labels/{name}.yaml"))).unwrap();
    set.classes.iter().map(|c| c.color).collect()
}

#[test]
fn shipped_label_sets_are_valid() {
    for (name, n, traversable) in [("cityscapes", 20, 3), ("nclt", 14, 4), ("tartanair", 30, 5)] {
        let set = mlmap::datasets::LabelSet::from_file(repo(&format!("config/labels/{name}.yaml"))).unwrap();
        assert_eq!((set.name.as_str(), set.num_classes()), (name, n));
        assert_eq!(set.traversable.len(), traversable, "{name}");
    }
    let t = mlmap::datasets::LabelSet::from_file(repo("config/labels/tartanair.yaml")).unwrap();
    assert_eq!((t.map_raw(13), t.map_raw(64), t.map_raw(252), t.map_raw(14)), (0, 1, 29, 0));
    assert!(t.is_traversable(t.map_raw(222)) && !t.is_traversable(t.map_raw(152)));
    let n = mlmap::datasets::LabelSet::from_file(repo("config/labels/nclt.yaml")).unwrap();
    assert_eq!((n.name(11), n.color(1)), (Some("stair"), Some([30, 144, 250])));
}

#[test]
fn ply_has_per_layer_fields_and_one_point_per_known_cell() {
    let dir = tempfile::tempdir().unwrap();
    let (map, path) = occupancy_map("synthetic", SMALL_SYNTHETIC, dir.path());
    let ply = dir.path().join("cells.ply");
    let r = mlmap_json(&["export", path.to_str().unwrap(), "--format", "ply", "--out", ply.to_str().unwrap()]);
    let bytes = std::fs::read(&ply).unwrap();
    let end = bytes.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    let header = std::str::from_utf8(&bytes[..end]).unwrap();
    let lines: Vec<&str> = header.lines().collect();
    assert_eq!(&lines[..2], ["ply", "format binary_little_endian 1.0"]);
    let props: Vec<&str> = lines.iter().filter_map(|l| l.strip_prefix("property ")).collect();
    assert_eq!(
        props,
        ["float x", "float y", "float z", "uchar occupancy_state", "float occupancy_p", "float occupancy_var"]
    );
    let (l, g) = map.layer("occupancy").unwrap();
    let n = mlmap_io::export::known_cells(&map, l, g).len();
    assert!(lines.contains(&format!("element vertex {n}").as_str()));
    assert_eq!(r["items"].as_u64().unwrap() as usize, n);
    let record = 3 * 4 + 1 + 4 + 4;
    assert_eq!(bytes.len(), end + n * record);
    // First vertex: a cell centre of a known cell with its state and probability.
    let f = |o: usize| f32::from_le_bytes(bytes[end + o..end + o + 4].try_into().unwrap());
    let (x, y, z) = (f(0) as f64, f(4) as f64, f(8) as f64);
    let state = bytes[end + 12];
    let p = f(13);
    let v = map.layer_value_at("occupancy", [x, y, z]).unwrap().unwrap();
    assert_eq!(state, if v.state == CellState::Occupied { 2 } else { 1 });
    assert_eq!(Some(p), v.p);
}

#[test]
fn png_export_draws_the_occupied_columns() {
    let dir = tempfile::tempdir().unwrap();
    let (_, path) = occupancy_map("synthetic", SMALL_SYNTHETIC, dir.path());
    let png = dir.path().join("top.png");
    let r = mlmap_json(&["export", path.to_str().unwrap(), "--format", "png", "--out", png.to_str().unwrap()]);
    assert!(r["items"].as_u64().unwrap() > 1000);
    let img = image::open(&png).unwrap().to_rgb8();
    assert!(img.width() > 50 && img.height() > 50);
    let background = img.pixels().filter(|p| p.0 == [40, 40, 40]).count();
    assert!(background < (img.width() * img.height()) as usize);
}

#[test]
fn octomap_baseline_writes_a_tree_and_reports_time_per_scan() {
    let dir = tempfile::tempdir().unwrap();
    let bt = dir.path().join("octomap.bt");
    let r = mlmap_json(&[
        "octomap",
        "--method",
        repo("config/methods/la3dm_bgkoctomap.yaml").to_str().unwrap(),
        "--dataset",
        repo("config/datasets/synthetic.yaml").to_str().unwrap(),
        "--set",
        "scan_num=4",
        // synthetic.yaml sets no map max_range (unlimited); one set here must reach OctoMap.
        "--set",
        "max_range=20",
        "--prob-hit",
        "0.8",
        "--out",
        bt.to_str().unwrap(),
    ]);
    assert_eq!(r["scans"], 4);
    assert_eq!(r["scan_ms"].as_array().unwrap().len(), 4);
    assert!(r["per_scan_ms"]["median"].as_f64().unwrap() > 0.0);
    assert_eq!(r["max_range"], 20.0);
    assert!((r["prob_hit"].as_f64().unwrap() - 0.8).abs() < 1e-5);
    assert!((r["prob_miss"].as_f64().unwrap() - 0.4).abs() < 1e-5);
    let tree = OcTree::read_bt(&bt).unwrap();
    assert_eq!(tree.resolution(), 0.1);
    assert_eq!(tree.num_leaves() as u64, r["leaves"].as_u64().unwrap());
    if tool("convert_octree") {
        let o = Command::new("convert_octree").arg(&bt).arg(dir.path().join("c.ot")).output().unwrap();
        assert!(o.status.success());
    }
}

fn check_eval(v: &Value) {
    for class in ["occupied", "free"] {
        for k in ["precision", "recall", "f1", "iou"] {
            let x = v[class][k].as_f64().unwrap_or_else(|| panic!("{class}.{k} missing in {v}"));
            assert!((0.0..=1.0).contains(&x), "{class}.{k} = {x}");
        }
    }
    for k in ["unknown_share", "unknown_share_occupied", "unknown_share_free"] {
        let x = v[k].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&x), "{k} = {x}");
    }
    let n = v["truth_cells"].as_u64().unwrap();
    assert_eq!(n, v["truth_occupied"].as_u64().unwrap() + v["truth_free"].as_u64().unwrap());
    assert!(n > 0);
}

#[test]
fn eval_occupancy_scores_bki_maps_and_the_octomap_baseline() {
    let Some(d) = data() else { return };
    let dir = tempfile::tempdir().unwrap();
    let truth = d.join("sim_unstructured/map.bt");
    let (_, path) = occupancy_map("sim_unstructured", &["compat=exact"], dir.path());
    let bki = mlmap_json(&["eval", "occupancy", "--truth", truth.to_str().unwrap(), "--map", path.to_str().unwrap()]);
    check_eval(&bki);
    assert_eq!(bki["layer"], "occupancy");
    // The BKI map is a useful one: most of its occupied calls are right.
    assert!(bki["occupied"]["precision"].as_f64().unwrap() > 0.5);
    assert!(bki["free"]["precision"].as_f64().unwrap() > 0.9);

    let bt = dir.path().join("octomap.bt");
    mlmap(&[
        "octomap",
        "--method",
        repo("config/methods/la3dm_bgkoctomap.yaml").to_str().unwrap(),
        "--dataset",
        repo("config/datasets/sim_unstructured.yaml").to_str().unwrap(),
        "--out",
        bt.to_str().unwrap(),
    ]);
    let octo =
        mlmap_json(&["eval", "occupancy", "--truth", truth.to_str().unwrap(), "--octomap", bt.to_str().unwrap()]);
    check_eval(&octo);
    assert_eq!(octo["truth_cells"], bki["truth_cells"]);
    // The shipped map.bt is OctoMap's own map of these scans (max_range 8, default model).
    assert_eq!(octo["occupied"]["f1"], 1.0);
    assert_eq!(octo["unknown_share"], 0.0);

    // A map scored against itself is perfect.
    let own = dir.path().join("own.bt");
    mlmap(&["export", path.to_str().unwrap(), "--format", "bt", "--out", own.to_str().unwrap()]);
    let selfscore =
        mlmap_json(&["eval", "occupancy", "--truth", own.to_str().unwrap(), "--map", path.to_str().unwrap()]);
    assert_eq!(selfscore["occupied"]["f1"], 1.0);
    assert_eq!(selfscore["free"]["f1"], 1.0);
    assert_eq!(selfscore["unknown_share"], 0.0);
}

#[test]
fn multilayer_exports_colour_traversability_and_write_every_layer_to_ply() {
    // The built-in synthetic world needs no shared data.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ml");
    mlmap(&[
        "run",
        "--method",
        repo("config/methods/multilayer.yaml").to_str().unwrap(),
        "--dataset",
        repo("config/datasets/synthetic.yaml").to_str().unwrap(),
        "--set",
        "scan_num=2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let m = out.join("map.mlmap");
    let map = mlmap::setup::load_map(&m).unwrap();
    let geo = map.geometry();

    // Traversability: P(traversable) red → green; variance on jet from 0 to the largest.
    let (l, g) = map.layer("traversability").unwrap();
    let known = mlmap_io::export::known_cells(&map, l, g);
    let by_cell: HashMap<[i32; 3], (f32, f32)> =
        known.iter().map(|(c, v)| (c.0, (v.p.unwrap(), v.variance.unwrap()))).collect();
    let vmax = by_cell.values().map(|v| v.1).fold(0.0f32, f32::max) as f64;
    for field in ["mean", "variance"] {
        let ot = dir.path().join(format!("trav_{field}.ot"));
        let r = mlmap_json(&[
            "export",
            m.to_str().unwrap(),
            "--format",
            "ot",
            "--layer",
            "traversability",
            "--field",
            field,
            "--out",
            ot.to_str().unwrap(),
        ]);
        assert_eq!(r["items"].as_u64().unwrap() as usize, known.len());
        let AnyTree::ColorOcTree(tree) = AnyTree::read(&ot).unwrap() else { panic!("a ColorOcTree") };
        for leaf in tree.leaves().unwrap().iter().step_by(101) {
            let (p, var) = by_cell[&geo.cell_of([leaf.x, leaf.y, leaf.z]).unwrap().0];
            let want = if field == "mean" {
                mlmap_io::render::red_green(p as f64)
            } else {
                mlmap_io::render::jet(var as f64 / vmax)
            };
            assert_eq!(leaf.color, Some(want));
            assert!(leaf.occupancy() > 0.5);
        }
    }
    // The semantic layer's palette is found from its class names (the synthetic label set).
    let sem = dir.path().join("sem.ot");
    let r = mlmap_json(&["export", m.to_str().unwrap(), "--format", "ot", "--out", sem.to_str().unwrap()]);
    assert_eq!((r["layer"].as_str(), r["palette"].as_str()), (Some("semantic"), Some("synthetic")));
    // .bt from the semantic layer's free/occupied state.
    let bt = dir.path().join("sem.bt");
    mlmap(&["export", m.to_str().unwrap(), "--format", "bt", "--out", bt.to_str().unwrap()]);
    let got: HashMap<[i32; 3], bool> = TruthMap::read(&bt).unwrap().cells.into_iter().collect();
    assert_eq!(got, states(&map, "semantic"));
    // A traversability layer has no occupancy to put in a .bt.
    let refused = Command::new(env!("CARGO_BIN_EXE_mlmap"))
        .args(["export", m.to_str().unwrap(), "--format", "bt", "--layer", "friction", "--out", bt.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!refused.status.success());

    let ply = dir.path().join("all.ply");
    mlmap(&["export", m.to_str().unwrap(), "--format", "ply", "--out", ply.to_str().unwrap()]);
    let bytes = std::fs::read(&ply).unwrap();
    let end = bytes.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    let header = std::str::from_utf8(&bytes[..end]).unwrap();
    for p in [
        "property uchar red",
        "property int semantic_class",
        "property float semantic_prob",
        "property float traversability_p",
        "property float semantic_traversability_var",
        "property float friction_mean",
        "property float friction_var",
    ] {
        assert!(header.contains(p), "{p} missing in\n{header}");
    }
    let n: usize = header.lines().find_map(|l| l.strip_prefix("element vertex ")).unwrap().parse().unwrap();
    assert_eq!(bytes.len(), end + n * (12 + 3 + 4 + 4 + 4 + 4 * 6));
}
