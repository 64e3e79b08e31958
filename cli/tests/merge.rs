//! Shards and merge: `mlmap run --scans A..B` maps a slice of a dataset and
//! `mlmap merge` adds the shards' maps. For layers whose evidence does not
//! read the map (semantic, occupancy, network traversability, Gaussian) the
//! sum equals the sequential map up to float summation order; the coupled
//! layer reads the semantic posterior when a scan goes in, so it differs.

mod common;

use std::path::{Path, PathBuf};

use common::{repo, shared_data};
use mlmap::core::Map;

fn mlmap(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_mlmap")).current_dir(repo()).args(args).output().unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `mlmap run` of a method and dataset into `out` (its map file returned), with `--set`s and extra arguments.
fn run(method: &str, dataset: &str, sets: &[&str], extra: &[&str], out: &Path) -> PathBuf {
    let mut args = vec!["run", "--method", method, "--dataset", dataset, "--out", s(out)];
    for set in sets {
        args.extend_from_slice(&["--set", set]);
    }
    args.extend_from_slice(extra);
    let o = mlmap(&args);
    assert!(o.status.success(), "mlmap {args:?}: {}", String::from_utf8_lossy(&o.stderr));
    out.join("map.mlmap")
}

/// Maps the dataset whole and in `shards`, merges the shards, and returns (sequential, merged).
fn sequential_and_merged(method: &str, dataset: &str, sets: &[&str], shards: &[&str], dir: &Path) -> (Map, Map) {
    let whole = run(method, dataset, sets, &[], &dir.join("whole"));
    let parts: Vec<PathBuf> = shards
        .iter()
        .enumerate()
        .map(|(i, range)| run(method, dataset, sets, &["--scans", range], &dir.join(format!("shard{i}"))))
        .collect();
    let merged = dir.join("merged.mlmap");
    let mut args = vec!["merge", "--out", s(&merged)];
    args.extend(parts.iter().map(|p| s(p)));
    let o = mlmap(&args);
    assert!(o.status.success(), "mlmap merge: {}", String::from_utf8_lossy(&o.stderr));
    (mlmap::setup::load_map(&whole).unwrap(), mlmap::setup::load_map(&merged).unwrap())
}

/// The largest relative difference of one layer's statistics between two
/// maps (their blocks must be the same).
fn largest_difference(a: &Map, b: &Map, layer: &str) -> f64 {
    let ((_, ga), (_, gb)) = (a.layer(layer).unwrap(), b.layer(layer).unwrap());
    let keys = ga.sorted_keys();
    assert_eq!(keys, gb.sorted_keys(), "layer {layer}: the blocks differ");
    let mut worst = 0.0f64;
    for k in keys {
        let (x, y) = (ga.block(k).unwrap(), gb.block(k).unwrap());
        for (p, q) in x.cells().flatten().zip(y.cells().flatten()) {
            let scale = p.abs().max(q.abs()).max(f32::MIN_POSITIVE) as f64;
            worst = worst.max((p - q).abs() as f64 / scale);
        }
    }
    worst
}

/// Σ|a − b| / Σ|a| over one layer's statistics (blocks of `a`).
fn l1_difference(a: &Map, b: &Map, layer: &str) -> f64 {
    let ((_, ga), (_, gb)) = (a.layer(layer).unwrap(), b.layer(layer).unwrap());
    let (mut diff, mut total) = (0.0f64, 0.0f64);
    for k in ga.sorted_keys() {
        let x = ga.block(k).unwrap();
        let Some(y) = gb.block(k) else { continue };
        for (p, q) in x.cells().flatten().zip(y.cells().flatten()) {
            diff += (p - q).abs() as f64;
            total += p.abs() as f64;
        }
    }
    diff / total.max(f64::MIN_POSITIVE)
}

#[test]
fn merged_shards_of_the_synthetic_world_equal_the_sequential_map() {
    let dir = tempfile::tempdir().unwrap();
    let sets = ["scan_num=4", "resolution=0.3"];
    let (whole, merged) = sequential_and_merged(
        "config/methods/multilayer.yaml",
        "config/datasets/synthetic.yaml",
        &sets,
        &["0..2", "2.."],
        &dir.path().join("multilayer"),
    );
    assert_eq!(merged.scans(), 4);
    for layer in ["semantic", "traversability", "friction"] {
        let d = largest_difference(&whole, &merged, layer);
        assert!(d <= 1e-5, "layer {layer}: relative difference {d}");
    }
    // The coupling draws from the semantic posterior of the map it goes into.
    eprintln!(
        "semantic_traversability (coupled): statistics differ by {:.2} % (L1, relative)",
        100.0 * l1_difference(&whole, &merged, "semantic_traversability")
    );

    let (whole, merged) = sequential_and_merged(
        "config/methods/la3dm_bgkoctomap.yaml",
        "config/datasets/synthetic.yaml",
        &["scan_num=3", "max_range=10"],
        &["0..1", "1..2", "2..3"],
        &dir.path().join("occupancy"),
    );
    assert_eq!(merged.scans(), 3);
    let d = largest_difference(&whole, &merged, "occupancy");
    assert!(d <= 1e-5, "occupancy: relative difference {d}");
}

#[test]
fn maps_that_differ_are_not_merged_and_bad_slices_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let synthetic = "config/datasets/synthetic.yaml";
    let a = run(
        "config/methods/semantic_bki.yaml",
        synthetic,
        &["scan_num=2"],
        &["--scans", "0..1"],
        &dir.path().join("a"),
    );
    let b = run(
        "config/methods/semantic_bki.yaml",
        synthetic,
        &["scan_num=2", "ell=0.5"],
        &["--scans", "1..2"],
        &dir.path().join("b"),
    );
    let out = dir.path().join("merged.mlmap");
    let o = mlmap(&["merge", "--out", s(&out), s(&a), s(&b)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("cannot merge") && err.contains("kernel"), "{err}");
    assert!(err.contains(s(&a)) && err.contains(s(&b)), "the error names both maps: {err}");
    assert!(!out.exists(), "nothing is written when the merge fails");

    let c = dir.path().join("c");
    let base = ["run", "--dataset", synthetic, "--set", "scan_num=2", "--out", s(&c)];
    for (extra, why) in [
        (vec!["--scans", "0..5"], "has 2 scans"),
        (vec!["--scans", "2..1"], "ends before it starts"),
        (vec!["--scans", "x..1"], "not a scan number"),
        (vec!["--scans", "0..1", "--start", "1"], "cannot be used with"),
    ] {
        let o = mlmap(&[&base[..], &extra[..]].concat());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(why), "{extra:?}: {err}");
    }
}

/// Four shards of SemanticKITTI 08 at the S-BKI settings merged give the
/// sequential map's semantic statistics within 1e-5 relative.
#[test]
fn merged_shards_of_semantickitti_equal_the_sequential_map() {
    if shared_data("semantickitti/sequences/08").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (whole, merged) = sequential_and_merged(
        "config/methods/semantic_bki.yaml",
        "config/datasets/semantickitti.yaml",
        &[],
        &["0..3", "3..6", "6..8", "8..10"],
        dir.path(),
    );
    assert_eq!((whole.scans(), merged.scans()), (10, 10));
    let d = largest_difference(&whole, &merged, "semantic");
    eprintln!("SemanticKITTI 08, 4 shards: largest relative difference {d:.3e}");
    assert!(d <= 1e-5, "semantic: relative difference {d}");
}
