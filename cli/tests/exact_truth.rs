//! `mlmap eval occupancy --truth DATASET.yaml`: an mlmap map and an OctoMap
//! of the same synthetic run scored against the world's exact truth.

mod common;

use common::{json, mlmap};
use serde_json::Value;

#[test]
fn a_map_and_an_octomap_of_one_run_are_scored_on_the_same_exact_truth() {
    let tmp = tempfile::tempdir().unwrap();
    let world = tmp.path().join("world.yaml");
    let text = "format: synthetic\nlabel_set: synthetic\nnum_class: 14\nscan_num: 3\nmax_range: 20\n\
                synthetic:\n  scans: 3\n  lidar: { beams: 16, azimuth_steps: 256 }\n";
    std::fs::write(&world, text).unwrap();
    let (w, method) = (world.to_str().unwrap(), "config/methods/la3dm_bgkoctomap.yaml");
    let out = tmp.path().join("run");
    let bt = tmp.path().join("octomap.bt");
    let layers = "layers=[{type: occupancy}]";
    json(&["--json", "run", "--method", method, "--dataset", w, "--set", layers, "--out", out.to_str().unwrap()]);
    json(&["--json", "octomap", "--method", method, "--dataset", w, "--out", bt.to_str().unwrap()]);

    let map = out.join("map.mlmap");
    let bki = json(&["--json", "eval", "occupancy", "--truth", w, "--map", map.to_str().unwrap()]);
    let octomap = json(&["--json", "eval", "occupancy", "--truth", w, "--octomap", bt.to_str().unwrap()]);
    for e in [&bki, &octomap] {
        assert_eq!(e["truth_resolution"], 0.1, "{e}");
        let (occupied, cells) = (e["truth_occupied"].as_u64().unwrap(), e["truth_cells"].as_u64().unwrap());
        assert!(occupied > 1000 && cells > 10 * occupied, "{e}");
        for class in ["occupied", "free"] {
            let f1 = e[class]["f1"].as_f64().unwrap();
            assert!(f1 > 0.3 && f1 <= 1.0, "{class}: {e}");
        }
    }
    // The same lattice and the same run: the same truth cells for both.
    assert_eq!(bki["truth_cells"], octomap["truth_cells"]);
    let unknown = |e: &Value| e["unknown_share"].as_f64().unwrap();
    eprintln!("unknown share: BKI {}, OctoMap {}", unknown(&bki), unknown(&octomap));
    // OctoMap carves each ray up to its return, and the truth holds only the
    // cells such rays cross: those within the maps' 20 m are known to it.
    assert!(unknown(&octomap) < 0.15 && unknown(&bki) < 1.0, "{octomap}");

    let (ok, _, err) =
        mlmap(&["eval", "occupancy", "--truth", "config/datasets/semantickitti.yaml", "--map", map.to_str().unwrap()]);
    assert!(!ok && err.contains("format: synthetic"), "{err}");
}
