//! Bad input gets a clear error naming it, never a panic, and never changes
//! the map. The maps are of the built-in synthetic world (14 classes), so the
//! suite needs no data beside the checkout.

mod common;

use common::{config, map_dataset};
use mlmap::core::{file, Scan};

fn synthetic(sets: &[&str]) -> mlmap::config::RawConfig {
    let mut all = vec!["scan_num=3"];
    all.extend_from_slice(sets);
    config("semantic_bki.yaml", "synthetic.yaml", &all)
}

fn toy_map() -> mlmap::core::Map {
    map_dataset(&synthetic(&[]))
}

#[test]
fn labels_at_or_above_num_class_are_rejected_without_touching_the_map() {
    let mut map = toy_map();
    let before = file::to_bytes(&map).unwrap();
    let mut scan = Scan::in_map_frame(vec![[1.0, 1.0, 0.2], [1.1, 1.0, 0.2]], [0.0, 0.0, 0.5]);
    scan.labels = Some(vec![1, 14]);
    let err = map.insert(&scan).unwrap_err().to_string();
    assert!(err.contains("label 14") && err.contains("num_class 14") && err.contains("scan 3"), "{err}");
    assert_eq!(file::to_bytes(&map).unwrap(), before);
}

#[test]
fn la3dm_mode_ignores_out_of_range_labels_as_the_original() {
    let mut map = mlmap::setup::new_map(&synthetic(&["compat=la3dm"])).unwrap();
    let mut scan = Scan::in_map_frame(vec![[1.0, 1.0, 0.2], [1.2, 1.0, 0.2]], [0.0, 0.0, 0.5]);
    scan.labels = Some(vec![99, 2]);
    map.insert(&scan).expect("la3dm mode takes the scan, as the original does");
}

#[test]
fn empty_scans_are_skipped_and_all_nan_scans_are_errors() {
    let mut map = toy_map();
    let before = file::to_bytes(&map).unwrap();
    let mut empty = Scan::in_map_frame(Vec::new(), [0.0; 3]);
    empty.labels = Some(Vec::new());
    let r = map.insert(&empty).unwrap();
    assert_eq!(r.hits, 0);
    let mut nan = Scan::in_map_frame(vec![[f32::NAN, 0.0, 0.0], [0.0, f32::INFINITY, 0.0]], [0.0; 3]);
    nan.labels = Some(vec![1, 2]);
    let e = map.insert(&nan).unwrap_err().to_string();
    assert!(e.contains("all 2 points are NaN or infinite"), "{e}");
    // Only the scan counter moved (the empty scan).
    let after = mlmap_cli::summary::summarize(&map, None);
    let was = mlmap::setup::load_map_from_bytes(&before).unwrap();
    assert_eq!(after.cells, mlmap_cli::summary::summarize(&was, None).cells);
}

#[test]
fn coordinates_outside_the_key_range_are_an_error() {
    // Without a range limit (in exact mode returns beyond max_range are simply dropped).
    let mut map = map_dataset(&synthetic(&["max_range=-1"]));
    let before = file::to_bytes(&map).unwrap();
    let mut scan = Scan::in_map_frame(vec![[1.0, 1.0, 0.2], [1.0e6, 0.0, 0.0]], [0.0; 3]);
    scan.labels = Some(vec![1, 1]);
    let err = map.insert(&scan).unwrap_err().to_string();
    assert!(err.contains("outside the key range"), "{err}");
    assert_eq!(file::to_bytes(&map).unwrap(), before);
}

#[test]
fn scans_without_labels_are_rejected_by_a_semantic_only_map() {
    let mut map = toy_map();
    let scan = Scan::in_map_frame(vec![[1.0, 1.0, 0.2]], [0.0; 3]);
    let err = map.insert(&scan).unwrap_err().to_string();
    assert!(err.contains("no layer can use it") && err.contains("no per-point labels"), "{err}");
}

#[test]
fn bad_parameters_are_errors_naming_them() {
    for (set, word) in [
        ("resolution=-0.1", "resolution"),
        ("block_depth=1", "block_depth"),
        ("ell=0", "ell"),
        ("free_resolution=0", "free_resolution"),
        ("compat=fast", "compat"),
        ("num_class=1", "num_class"),
    ] {
        let cfg = synthetic(&[set]);
        let err = format!("{:#}", mlmap::setup::new_map(&cfg).err().unwrap_or_else(|| panic!("{set} accepted")));
        assert!(err.contains(word), "{set}: {err}");
    }
}
