//! ColorOcTree: colours survive `.ot` files, and colour needs an existing node.

mod common;

use common::{sample_color_octree, sample_log_odds};
use octomap_bridge::{AnyTree, ColorOcTree, Error};

#[test]
fn ot_round_trip_keeps_colours() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("color.ot");
    let mut tree = sample_color_octree();
    tree.write_ot(&path).unwrap();

    let AnyTree::ColorOcTree(loaded) = AnyTree::read_ot(&path).unwrap() else {
        panic!("a ColorOcTree file must read back as a ColorOcTree");
    };
    let leaves = loaded.leaves().unwrap();
    assert_eq!(leaves, tree.leaves().unwrap());
    assert_eq!(leaves.len(), sample_log_odds().len());
    for (index, ([x, y, z], _)) in sample_log_odds().into_iter().enumerate() {
        let shade = (index * 9) as u8;
        let leaf = leaves
            .iter()
            .find(|leaf| (leaf.x - x).abs() < 1e-4 && (leaf.y - y).abs() < 1e-4 && (leaf.z - z).abs() < 1e-4)
            .unwrap();
        assert_eq!(leaf.color, Some([shade, 255 - shade, 17]));
    }
}

#[test]
fn octree_leaves_have_no_colour_and_colour_leaves_default_to_white() {
    assert!(common::sample_octree().leaves().unwrap().iter().all(|leaf| leaf.color.is_none()));
    let mut tree = ColorOcTree::new(0.1).unwrap();
    tree.set_node_log_odds(0.05, 0.05, 0.05, 1.0).unwrap();
    assert_eq!(tree.leaves().unwrap()[0].color, Some([255, 255, 255]));
}

#[test]
fn colouring_needs_an_existing_node() {
    let mut tree = ColorOcTree::new(0.1).unwrap();
    let error = tree.set_node_color(1.0, 2.0, 3.0, [1, 2, 3]).unwrap_err();
    assert!(matches!(error, Error::NoNodeAt { .. }), "{error}");
}
