//! `mlmap eval occupancy --truth` on the synthetic world with moving objects
//! (`config/datasets/synthetic_moving.yaml`, cut down to 8 frames of a sparse
//! LiDAR): the truth is the world at the end of the run, and `ghost` counts the
//! cells a map still calls OCCUPIED where an object has left.

mod common;

use std::path::{Path, PathBuf};

use common::{json, mlmap, repo};
use serde_json::Value;
use serde_yaml_ng::Value as Yaml;

/// The shipped moving world with 8 frames of a 16 × 256 LiDAR mapped to 20 m,
/// written to `dir/NAME.yaml`; without its moving objects unless `moving`.
fn small_world(dir: &Path, name: &str, moving: bool) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("config/datasets/synthetic_moving.yaml")).unwrap();
    let mut world: Yaml = serde_yaml_ng::from_str(&text).unwrap();
    world["scan_num"] = 8.into();
    world["max_range"] = 20.into();
    let synthetic = &mut world["synthetic"];
    synthetic["scans"] = 8.into();
    synthetic["lidar"]["beams"] = 16.into();
    synthetic["lidar"]["azimuth_steps"] = 256.into();
    let section = synthetic.as_mapping_mut().unwrap();
    assert!(section.contains_key("moving"), "the shipped file moves something");
    if !moving {
        section.remove("moving");
    }
    let path = dir.join(format!("{name}.yaml"));
    std::fs::write(&path, serde_yaml_ng::to_string(&world).unwrap()).unwrap();
    path
}

/// Maps `world` with BKI (`scans`: `A..B` or all) into `dir/NAME/map.mlmap`.
fn bki_map(world: &Path, dir: &Path, name: &str, scans: Option<&str>) -> PathBuf {
    let out = dir.join(name);
    let (w, o) = (world.to_str().unwrap(), out.to_str().unwrap());
    let mut args = vec!["--json", "run", "--method", "config/methods/la3dm_bgkoctomap.yaml", "--dataset", w];
    args.extend(["--set", "layers=[{type: occupancy}]", "--out", o]);
    if let Some(range) = scans {
        args.extend(["--scans", range]);
    }
    json(&args);
    out.join("map.mlmap")
}

/// The ghost cells and swept cells of an evaluation, checked for consistency.
fn ghosts(e: &Value) -> (u64, u64) {
    let ghost = e.get("ghost").unwrap_or_else(|| panic!("a world with moving objects has `ghost`: {e}"));
    let (cells, swept) = (ghost["cells"].as_u64().unwrap(), ghost["swept_cells"].as_u64().unwrap());
    assert!(cells <= swept, "ghosts are swept cells: {e}");
    assert!(swept > 0 && swept <= e["truth_free"].as_u64().unwrap(), "swept cells are FREE truth cells: {e}");
    (cells, swept)
}

#[test]
fn ghost_cells_are_what_a_map_keeps_of_objects_that_left() {
    let tmp = tempfile::tempdir().unwrap();
    let (moving, still) = (small_world(tmp.path(), "moving", true), small_world(tmp.path(), "still", false));
    let whole_run = bki_map(&moving, tmp.path(), "whole", None);
    // The objects of frames 0-3 without the free space later frames saw where
    // they had been: ghosts must be there.
    let early = bki_map(&moving, tmp.path(), "early", Some("0..4"));
    // The same frames of the world without objects: no object to keep.
    let still_early = bki_map(&still, tmp.path(), "still_early", Some("0..4"));
    let bt = tmp.path().join("octomap.bt");
    let (m, method) = (moving.to_str().unwrap(), "config/methods/la3dm_bgkoctomap.yaml");
    json(&["--json", "octomap", "--method", method, "--dataset", m, "--out", bt.to_str().unwrap()]);

    let eval =
        |what: &str, file: &Path| json(&["--json", "eval", "occupancy", "--truth", m, what, file.to_str().unwrap()]);
    let whole_run = eval("--map", &whole_run);
    let early = eval("--map", &early);
    let still_early = eval("--map", &still_early);
    let octomap = eval("--octomap", &bt);
    let (early_ghosts, swept) = ghosts(&early);
    let (still_ghosts, _) = ghosts(&still_early);
    for e in [&whole_run, &octomap] {
        assert_eq!(ghosts(e).1, swept, "one truth, one set of swept cells: {e}");
    }
    eprintln!(
        "ghost cells of {swept} swept: BKI whole run {}, frames 0-3 {early_ghosts}, without objects {still_ghosts}; OctoMap {}",
        ghosts(&whole_run).0,
        ghosts(&octomap).0
    );
    assert!(early_ghosts > 50, "a map of the early frames keeps the objects they saw: {early}");
    // Without objects, only the kernel's spill from static surfaces lands in swept cells.
    assert!(early_ghosts > 3 * still_ghosts, "{early_ghosts} ghosts against {still_ghosts} without objects");

    // Against a world where nothing moves there is nothing to count.
    let s = still.to_str().unwrap();
    let static_truth = json(&["--json", "eval", "occupancy", "--truth", s, "--octomap", bt.to_str().unwrap()]);
    assert!(static_truth.get("ghost").is_none(), "{static_truth}");
    let (ok, text, err) = mlmap(&["eval", "occupancy", "--truth", m, "--octomap", bt.to_str().unwrap()]);
    assert!(ok && text.contains(&format!("ghost cells {} of {swept} swept", ghosts(&octomap).0)), "{text}{err}");
}
