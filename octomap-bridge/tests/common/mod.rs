//! Helpers shared by the integration tests. Each test binary uses a different subset.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use octomap_bridge::{ColorOcTree, Leaf, OcTree};

/// Says why a test is skipped; with `MLMAP_REQUIRE_DATA=1` (set by `.ci/run`)
/// fails instead. The rule of `mlmap_core::testing::skip`, which this crate
/// may not depend on.
pub fn skip(reason: &str) {
    if std::env::var("MLMAP_REQUIRE_DATA").is_ok_and(|v| v == "1") {
        panic!("MLMAP_REQUIRE_DATA=1 and this test would skip: {reason}");
    }
    eprintln!("SKIPPED {reason}");
}

/// A file of the shared la3dm simulation data, or `None` (with a message saying why the
/// test is skipped) in a checkout without `../shared`.
pub fn shared_la3dm_map(scene: &str) -> Option<PathBuf> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/la3dm-sim").join(scene).join("map.bt");
    if path.is_file() {
        Some(path)
    } else {
        skip(&format!("shared test data {} is absent (see ../shared/data/README.md)", path.display()));
        None
    }
}

/// Log-odds values on a small grid: occupied, free and uncertain leaves, some at the
/// clamping thresholds, one pruned block of eight identical voxels.
pub fn sample_log_odds() -> Vec<([f64; 3], f32)> {
    let mut cells = Vec::new();
    for i in 0..6 {
        for j in 0..4 {
            let log_odds = match (i + j) % 4 {
                0 => 3.5,
                1 => -2.0,
                2 => 0.85,
                _ => -0.4,
            };
            cells.push(([0.05 + 0.1 * f64::from(i), 0.05 + 0.1 * f64::from(j), 0.25], log_odds));
        }
    }
    // Eight voxels filling one 0.2 m cube, all free: prune() merges them.
    for dx in [0.05, 0.15] {
        for dy in [0.05, 0.15] {
            for dz in [0.05, 0.15] {
                cells.push(([1.6 + dx, 1.6 + dy, 1.6 + dz], -2.0));
            }
        }
    }
    cells
}

pub fn sample_octree() -> OcTree {
    let mut tree = OcTree::new(0.1).unwrap();
    for ([x, y, z], log_odds) in sample_log_odds() {
        tree.set_node_log_odds(x, y, z, log_odds).unwrap();
    }
    tree.update_inner_occupancy();
    tree
}

pub fn sample_color_octree() -> ColorOcTree {
    let mut tree = ColorOcTree::new(0.1).unwrap();
    for (index, ([x, y, z], log_odds)) in sample_log_odds().into_iter().enumerate() {
        tree.set_node_log_odds(x, y, z, log_odds).unwrap();
        let shade = (index * 9) as u8;
        tree.set_node_color(x, y, z, [shade, 255 - shade, 17]).unwrap();
    }
    tree.update_inner_occupancy();
    tree
}

/// Leaves sorted by position, for comparing trees whose traversal order may differ.
pub fn sorted_leaves(leaves: Vec<Leaf>) -> Vec<Leaf> {
    let mut leaves = leaves;
    leaves.sort_by(|a, b| (a.x, a.y, a.z, a.depth).partial_cmp(&(b.x, b.y, b.z, b.depth)).unwrap());
    leaves
}
