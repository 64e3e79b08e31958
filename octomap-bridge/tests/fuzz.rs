//! Seeded mutation tests of the `.bt` / `.ot` readers and of the tree bodies
//! from memory (the harness of `mlmap_core::testing::fuzz`, included by path
//! because this crate may not depend on mlmap). liboctomap trusts its input,
//! so whatever reaches it must have been checked in Rust: a mutant that
//! aborts the process here is a hole in `src/read.rs`'s validation.

mod common;
#[allow(dead_code)]
#[path = "../../core/src/testing/fuzz.rs"]
mod fuzz;

use common::{sample_color_octree, sample_octree};
use fuzz::{CappedAlloc, Target};
use octomap_bridge::{AnyTree, ColorOcTree, OcTree, Tree, TreeKind};

// No small input justifies a gigabyte: such a request aborts here on every machine.
#[global_allocator]
static ALLOC: CappedAlloc = CappedAlloc::new(1 << 30);

fn target(reader: &str) -> Target {
    Target::new(reader).dirs(env!("CARGO_MANIFEST_DIR"), env!("CARGO_TARGET_TMPDIR"))
}

/// A tree that was read is also used: its leaves listed, a voxel searched.
fn touch<K: TreeKind>(tree: &Tree<K>) -> Result<(), String> {
    tree.leaves().map_err(|e| e.to_string())?;
    tree.search(0.05, 0.05, 0.25);
    Ok(())
}

/// Writes `bytes` to a fresh folder and reads it with `read`.
fn read_file<T>(
    name: &str,
    bytes: &[u8],
    read: impl Fn(&std::path::Path) -> Result<T, octomap_bridge::Error>,
) -> Result<T, String> {
    let dir = tempfile::tempdir().map_err(|e| format!("temp dir: {e}"))?;
    let path = dir.path().join(name);
    std::fs::write(&path, bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    read(&path).map_err(|e| e.to_string())
}

/// A few leaves only: the seeds stay small, so mutations land on every part.
fn small_octree() -> OcTree {
    let mut tree = OcTree::new(0.1).unwrap();
    for (i, log_odds) in [3.5, -2.0, 0.85, -0.4].into_iter().enumerate() {
        tree.set_node_log_odds(0.05 + 0.1 * i as f64, 0.05, 0.25, log_odds).unwrap();
    }
    tree.update_inner_occupancy();
    tree
}

fn file_bytes(write: impl FnOnce(&std::path::Path)) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("seed");
    write(&path);
    std::fs::read(&path).unwrap()
}

fn bt_seeds() -> Vec<Vec<u8>> {
    let mut max_likelihood = sample_octree();
    max_likelihood.to_max_likelihood();
    max_likelihood.prune();
    vec![
        file_bytes(|p| small_octree().write_bt(p).unwrap()),
        file_bytes(|p| max_likelihood.write_bt(p).unwrap()),
        file_bytes(|p| OcTree::new(0.2).unwrap().write_bt(p).unwrap()),
    ]
}

fn ot_seeds() -> Vec<Vec<u8>> {
    vec![
        file_bytes(|p| small_octree().write_ot(p).unwrap()),
        file_bytes(|p| sample_color_octree().write_ot(p).unwrap()),
        file_bytes(|p| ColorOcTree::new(0.05).unwrap().write_ot(p).unwrap()),
    ]
}

#[test]
fn bt_files() {
    // Text mode too: the header's `size` and `res` also get extreme numbers.
    let mut t = target("octomap-bt").text();
    for seed in bt_seeds() {
        t = t.seed(seed);
    }
    t.run(|bytes| touch(&read_file("fuzz.bt", bytes, |p| OcTree::read_bt(p))?));
}

#[test]
fn ot_files() {
    let mut t = target("octomap-ot").text();
    for seed in ot_seeds() {
        t = t.seed(seed);
    }
    t.run(|bytes| match read_file("fuzz.ot", bytes, |p| AnyTree::read_ot(p))? {
        AnyTree::OcTree(tree) => touch(&tree),
        AnyTree::ColorOcTree(tree) => touch(&tree),
    });
}

/// Either format, recognised by content (`AnyTree::read`).
#[test]
fn files_of_either_format() {
    let mut t = target("octomap-any").text();
    for seed in bt_seeds().into_iter().chain(ot_seeds()) {
        t = t.seed(seed);
    }
    t.run(|bytes| match read_file("fuzz.octree", bytes, |p| AnyTree::read(p))? {
        AnyTree::OcTree(tree) => touch(&tree),
        AnyTree::ColorOcTree(tree) => touch(&tree),
    });
}

#[test]
fn binary_data() {
    let mut max_likelihood = sample_octree();
    max_likelihood.to_max_likelihood();
    target("octomap-binary-data")
        .seed(small_octree().binary_data().unwrap())
        .seed(max_likelihood.binary_data().unwrap())
        .run(|bytes| touch(&OcTree::from_binary_data(bytes, 0.1).map_err(|e| e.to_string())?));
}

/// An `octomap_msgs/Octomap` body of either kind: the message's id would say which, so
/// every mutant is read as both; it must be one of them.
#[test]
fn full_data() {
    target("octomap-full-data")
        .seed(small_octree().full_data().unwrap())
        .seed(sample_color_octree().full_data().unwrap())
        .run(|bytes| {
            let plain = OcTree::from_full_data(bytes, 0.1).map_err(|e| e.to_string()).and_then(|t| touch(&t));
            let colour = ColorOcTree::from_full_data(bytes, 0.1).map_err(|e| e.to_string()).and_then(|t| touch(&t));
            match (plain, colour) {
                (Err(p), Err(c)) => Err(format!("as an OcTree: {p}; as a ColorOcTree: {c}")),
                _ => Ok(()),
            }
        });
}
