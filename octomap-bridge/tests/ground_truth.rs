//! The shared la3dm ground-truth maps (written by OctoMap) read with the numbers OctoMap
//! itself reports for them (../shared/spec/dependencies.md §6).

mod common;

use std::time::Instant;

use octomap_bridge::OcTree;

#[test]
fn sim_structured_map_has_octomaps_numbers() {
    let Some(path) = common::shared_la3dm_map("sim_structured") else {
        return;
    };
    let tree = OcTree::read_bt(&path).unwrap();
    assert_eq!(tree.resolution(), 0.1);
    assert_eq!(tree.size(), 171_287);
    assert_eq!(tree.num_leaves(), 138_477);
    assert!(tree.memory_usage() > 0);

    let started = Instant::now();
    let leaves = tree.leaves().unwrap();
    eprintln!("leaves() of {} leaves took {:?}", leaves.len(), started.elapsed());
    assert_eq!(leaves.len(), 138_477);

    // A .bt map holds only free and occupied leaves, at the clamping thresholds.
    let model = tree.sensor_model();
    let occupied = leaves.iter().filter(|leaf| leaf.occupancy() > model.occupancy_thres).count();
    eprintln!("{occupied} occupied, {} free leaves", leaves.len() - occupied);
    assert!(occupied > 0 && occupied < leaves.len());
    for leaf in &leaves {
        let expected =
            if leaf.occupancy() > model.occupancy_thres { model.clamping_thres_max } else { model.clamping_thres_min };
        approx::assert_abs_diff_eq!(leaf.occupancy(), expected, epsilon = 1e-6);
        assert!((leaf.size - 0.1 * f64::from(1u32 << (16 - leaf.depth))).abs() < 1e-6);
        assert_eq!(tree.search(leaf.x, leaf.y, leaf.z), Some(leaf.occupancy()));
    }
}

#[test]
fn sim_structured_map_rewrites_byte_for_byte() {
    let Some(path) = common::shared_la3dm_map("sim_structured") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("map.bt");
    OcTree::read_bt(&path).unwrap().write_bt(&copy).unwrap();
    assert_eq!(std::fs::read(&copy).unwrap(), std::fs::read(&path).unwrap());
}

#[test]
fn sim_unstructured_map_reads() {
    let Some(path) = common::shared_la3dm_map("sim_unstructured") else {
        return;
    };
    let tree = OcTree::read_bt(&path).unwrap();
    assert_eq!(tree.resolution(), 0.1);
    assert_eq!(tree.size(), 113_283, "the node count in the file's header");
    assert_eq!(tree.leaves().unwrap().len(), tree.num_leaves());
    eprintln!("sim_unstructured: {} nodes, {} leaves", tree.size(), tree.num_leaves());
}

#[test]
fn leaves_of_a_large_tree_come_out_quickly() {
    // About 200k leaves, the size the brief asks to stay fast for.
    let mut tree = OcTree::new(0.1).unwrap();
    for i in 0..500 {
        for j in 0..400 {
            let log_odds = if (i + j) % 3 == 0 { 1.0 } else { -1.0 };
            let (x, y) = (0.05 + 0.1 * f64::from(i), 0.05 + 0.1 * f64::from(j));
            tree.set_node_log_odds(x, y, 0.05, log_odds).unwrap();
        }
    }
    tree.update_inner_occupancy();
    let started = Instant::now();
    let leaves = tree.leaves().unwrap();
    let elapsed = started.elapsed();
    eprintln!("leaves() of {} leaves took {elapsed:?}", leaves.len());
    assert_eq!(leaves.len(), 200_000);
    assert!(elapsed.as_secs_f64() < 2.0, "leaves() took {elapsed:?}");
}
