//! Trees written by this crate and read back by this crate keep every leaf.

mod common;

use common::{sample_log_odds, sample_octree, sorted_leaves};
use octomap_bridge::{AnyTree, OcTree};

fn read_ot_octree(path: &std::path::Path) -> OcTree {
    match AnyTree::read_ot(path).unwrap() {
        AnyTree::OcTree(tree) => tree,
        other => panic!("expected an OcTree, read a {}", other.type_name()),
    }
}

#[test]
fn ot_round_trip_keeps_every_leaf_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sample.ot");
    let mut tree = sample_octree();
    tree.write_ot(&path).unwrap();

    let loaded = read_ot_octree(&path);
    assert_eq!(loaded.resolution(), tree.resolution());
    assert_eq!(loaded.size(), tree.size());
    assert_eq!(loaded.num_leaves(), sample_log_odds().len());
    assert_eq!(loaded.leaves().unwrap(), tree.leaves().unwrap());
    for ([x, y, z], _) in sample_log_odds() {
        assert_eq!(loaded.search(x, y, z), tree.search(x, y, z));
    }
}

#[test]
fn ot_round_trip_keeps_pruned_leaves() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("pruned.ot");
    let mut tree = sample_octree();
    let leaves_before = tree.num_leaves();
    tree.prune();
    assert_eq!(tree.num_leaves(), leaves_before - 7, "eight free voxels merge into one");
    tree.write_ot(&path).unwrap();

    let loaded = read_ot_octree(&path);
    let leaves = loaded.leaves().unwrap();
    assert_eq!(leaves, tree.leaves().unwrap());
    let merged = leaves.iter().find(|leaf| leaf.depth == 15).expect("a pruned leaf");
    assert!((merged.size - 0.2).abs() < 1e-9);

    let mut expanded = loaded;
    expanded.expand();
    assert_eq!(expanded.num_leaves(), leaves_before, "expand() undoes prune()");
}

#[test]
fn ot_written_after_lazy_updates_has_fresh_inner_nodes() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lazy.ot");
    let mut tree = OcTree::new(0.1).unwrap();
    tree.set_node_log_odds(0.05, 0.05, 0.05, 3.0).unwrap();
    // No update_inner_occupancy(): write_ot must refresh the inner nodes itself. Readers
    // that look at coarse depths (viewers, OctoMap's depth-limited search) see them.
    tree.write_ot(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let body = bytes.windows(5).position(|w| w == b"data\n").unwrap() + 5;
    let root_log_odds = f32::from_le_bytes(bytes[body..body + 4].try_into().unwrap());
    assert_eq!(root_log_odds, 3.0, "the root holds the maximum of its children");
    assert_eq!(read_ot_octree(&path).leaves().unwrap(), tree.leaves().unwrap());
}

#[test]
fn bt_round_trip_of_a_max_likelihood_tree_keeps_every_leaf_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sample.bt");
    let mut tree = sample_octree();
    tree.to_max_likelihood();
    tree.write_bt(&path).unwrap();

    let loaded = OcTree::read_bt(&path).unwrap();
    assert_eq!(loaded.resolution(), tree.resolution());
    assert_eq!(loaded.size(), tree.size());
    assert_eq!(loaded.leaves().unwrap(), tree.leaves().unwrap());
}

#[test]
fn bt_keeps_the_state_of_every_leaf() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("states.bt");
    let tree = sample_octree();
    let model = tree.sensor_model();
    let leaves_before = tree.leaves().unwrap();
    tree.write_bt(&path).unwrap();
    assert_eq!(
        tree.leaves().unwrap(),
        leaves_before,
        "write_bt must not turn the tree itself into its maximum-likelihood version"
    );

    let loaded = OcTree::read_bt(&path).unwrap();
    let written = sorted_leaves(tree.leaves().unwrap());
    let read = sorted_leaves(loaded.leaves().unwrap());
    assert_eq!(read.len(), written.len());
    for (before, after) in written.iter().zip(&read) {
        assert_eq!((before.x, before.y, before.z, before.depth), (after.x, after.y, after.z, after.depth));
        let occupied = before.occupancy() > model.occupancy_thres;
        assert_eq!(after.occupancy() > model.occupancy_thres, occupied, "{before:?}");
        let clamped = if occupied { model.clamping_thres_max } else { model.clamping_thres_min };
        approx::assert_abs_diff_eq!(after.occupancy(), clamped, epsilon = 1e-6);
    }
}

#[test]
fn a_scanned_tree_survives_both_formats() {
    let dir = tempfile::tempdir().unwrap();
    let mut tree = OcTree::new(0.05).unwrap();
    let sphere: Vec<[f32; 3]> = (0..2000)
        .map(|i| {
            let azimuth = i as f32 * 0.0314;
            let elevation = (i % 40) as f32 * 0.02 - 0.4;
            [3.0 * azimuth.cos() * elevation.cos(), 3.0 * azimuth.sin() * elevation.cos(), 3.0 * elevation.sin()]
        })
        .collect();
    tree.insert_point_cloud(&sphere, [0.0, 0.0, 0.0], None).unwrap();
    assert!(tree.num_leaves() > 1000);

    tree.write_ot(dir.path().join("scan.ot")).unwrap();
    let from_ot = read_ot_octree(&dir.path().join("scan.ot"));
    assert_eq!(from_ot.leaves().unwrap(), tree.leaves().unwrap());

    tree.to_max_likelihood();
    tree.write_bt(dir.path().join("scan.bt")).unwrap();
    let from_bt = OcTree::read_bt(dir.path().join("scan.bt")).unwrap();
    assert_eq!(from_bt.leaves().unwrap(), tree.leaves().unwrap());
}

#[test]
fn read_recognises_the_format_by_content() {
    let dir = tempfile::tempdir().unwrap();
    let mut tree = sample_octree();
    // Misleading extensions on purpose.
    tree.write_bt(dir.path().join("binary.ot")).unwrap();
    tree.write_ot(dir.path().join("full.bt")).unwrap();
    assert!(matches!(AnyTree::read(dir.path().join("binary.ot")).unwrap(), AnyTree::OcTree(_)));
    assert!(matches!(AnyTree::read(dir.path().join("full.bt")).unwrap(), AnyTree::OcTree(_)));
    assert!(OcTree::read_bt(dir.path().join("full.bt")).is_err());
    assert!(AnyTree::read_ot(dir.path().join("binary.ot")).is_err());
}

#[test]
fn an_empty_tree_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let mut tree = OcTree::new(0.25).unwrap();
    tree.write_bt(dir.path().join("empty.bt")).unwrap();
    tree.write_ot(dir.path().join("empty.ot")).unwrap();
    let from_bt = OcTree::read_bt(dir.path().join("empty.bt")).unwrap();
    assert_eq!((from_bt.size(), from_bt.resolution()), (0, 0.25));
    let from_ot = read_ot_octree(&dir.path().join("empty.ot"));
    assert_eq!((from_ot.size(), from_ot.resolution()), (0, 0.25));
    assert!(from_ot.leaves().unwrap().is_empty());
}
