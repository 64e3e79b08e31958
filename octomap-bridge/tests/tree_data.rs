//! Tree bodies in memory, as `octomap_msgs/Octomap` messages carry them: they are
//! exactly the files' bodies, and read back into the same trees.

mod common;

use common::{sample_color_octree, sample_octree};
use octomap_bridge::{ColorOcTree, Error, OcTree};

/// The bytes after a file's `data` line: its body.
fn file_body(path: &std::path::Path) -> Vec<u8> {
    let bytes = std::fs::read(path).unwrap();
    let start = bytes.windows(6).position(|w| w == b"\ndata\n").expect("a data line") + 6;
    bytes[start..].to_vec()
}

#[test]
fn binary_data_is_the_body_of_the_bt_file() {
    let dir = tempfile::tempdir().unwrap();
    let tree = sample_octree();
    tree.write_bt(dir.path().join("sample.bt")).unwrap();
    let data = tree.binary_data().unwrap();
    assert_eq!(data, file_body(&dir.path().join("sample.bt")));

    let read = OcTree::from_binary_data(&data, tree.resolution()).unwrap();
    let from_file = OcTree::read_bt(dir.path().join("sample.bt")).unwrap();
    assert_eq!(read.resolution(), tree.resolution());
    assert_eq!(read.size(), from_file.size());
    assert_eq!(read.leaves().unwrap(), from_file.leaves().unwrap());
}

#[test]
fn full_data_is_the_body_of_the_ot_file_and_keeps_every_log_odds() {
    let dir = tempfile::tempdir().unwrap();
    let mut tree = sample_octree();
    tree.write_ot(dir.path().join("sample.ot")).unwrap();
    let data = tree.full_data().unwrap();
    assert_eq!(data, file_body(&dir.path().join("sample.ot")));

    let read = OcTree::from_full_data(&data, tree.resolution()).unwrap();
    assert_eq!(read.size(), tree.size());
    assert_eq!(read.leaves().unwrap(), tree.leaves().unwrap());
}

#[test]
fn full_data_of_a_colour_tree_keeps_the_colours() {
    let mut tree = sample_color_octree();
    let read = ColorOcTree::from_full_data(&tree.full_data().unwrap(), 0.1).unwrap();
    assert_eq!(read.leaves().unwrap(), tree.leaves().unwrap());
}

#[test]
fn full_data_refreshes_inner_nodes_after_lazy_updates() {
    let mut tree = OcTree::new(0.1).unwrap();
    tree.set_node_log_odds(0.05, 0.05, 0.05, 3.0).unwrap();
    let data = tree.full_data().unwrap();
    let root_log_odds = f32::from_le_bytes(data[..4].try_into().unwrap());
    assert_eq!(root_log_odds, 3.0, "the root holds the maximum of its children");
}

#[test]
fn an_empty_tree_is_empty_data() {
    let mut tree = OcTree::new(0.2).unwrap();
    assert!(tree.binary_data().unwrap().is_empty());
    assert!(tree.full_data().unwrap().is_empty());
    let read = OcTree::from_binary_data(&[], 0.2).unwrap();
    assert_eq!((read.size(), read.resolution()), (0, 0.2));
    assert_eq!(OcTree::from_full_data(&[], 0.2).unwrap().size(), 0);
}

#[test]
fn broken_data_is_refused() {
    let mut tree = sample_octree();
    let binary = tree.binary_data().unwrap();
    let full = tree.full_data().unwrap();
    for length in [1, binary.len() / 2, binary.len() - 1] {
        let error = OcTree::from_binary_data(&binary[..length], 0.1).unwrap_err();
        assert!(matches!(error, Error::CorruptData { encoding: "binary", .. }), "{error}");
    }
    for length in [1, full.len() / 2, full.len() - 1] {
        let error = OcTree::from_full_data(&full[..length], 0.1).unwrap_err();
        assert!(error.to_string().contains("full OctoMap tree data is not readable"), "{error}");
    }
    assert!(matches!(OcTree::from_binary_data(&binary, 0.0), Err(Error::InvalidResolution(_))));
    assert!(matches!(OcTree::from_full_data(&full, f64::NAN), Err(Error::InvalidResolution(_))));
}
