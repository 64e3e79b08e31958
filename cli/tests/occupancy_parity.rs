//! LA3DM BGKOctoMap occupancy on `sim_structured` (reference-behaviour.md §1.10:
//! 200,292 leaves = 193,808 of 0.1 m + 6,406 of 0.2 m + 78 of 0.4 m; 19,160
//! OCCUPIED, 30,479 FREE, 150,653 UNKNOWN, counted over *pruned* leaves).
//!
//! The pruning difference: LA3DM prunes after every scan (8 siblings with the
//! same non-UNKNOWN state merge into their parent) and later scans then update
//! the merged node as one coarse cell, evaluating the kernel at its centre.
//! mlmap never prunes its statistics. So (1) the unpruned cell count must
//! equal the reference leaves expanded to 0.1 m (193,808 + 8·6,406 + 64·78 =
//! 250,048), (2) UNKNOWN cells are never merged, so their count compares
//! directly, and (3) pruning our final map the same way gives leaf counts
//! close to the reference; the remaining gap is the coarse updates.

mod common;

use common::{config, map_dataset, shared_data, within};
use mlmap::core::CellState;

/// LA3DM-style pruning of one bd-3 block: returns leaves per state and per size (0.1, 0.2, 0.4 m).
fn prune_block(states: &[CellState]) -> Vec<(CellState, usize)> {
    let n = 4;
    let mut leaves = Vec::new();
    let mut mids = Vec::new();
    for g in 0..8 {
        let (gx, gy, gz) = ((g & 4) >> 2, (g & 2) >> 1, g & 1);
        let members: Vec<CellState> = (0..8)
            .map(|c| {
                let (x, y, z) = (2 * gx + ((c & 4) >> 2), 2 * gy + ((c & 2) >> 1), 2 * gz + (c & 1));
                states[x + y * n + z * n * n]
            })
            .collect();
        if members[0] != CellState::Unknown && members.iter().all(|&s| s == members[0]) {
            mids.push(Some(members[0]));
        } else {
            mids.push(None);
            leaves.extend(members.into_iter().map(|s| (s, 0)));
        }
    }
    if mids.iter().all(|m| m.is_some() && *m == mids[0]) {
        return vec![(mids[0].unwrap(), 2)];
    }
    leaves.extend(mids.into_iter().flatten().map(|s| (s, 1)));
    leaves
}

#[test]
fn sim_structured_occupancy_matches_la3dm() {
    if shared_data("la3dm-sim/sim_structured").is_none() {
        return;
    }
    let map = map_dataset(&config("la3dm_bgkoctomap.yaml", "sim_structured.yaml", &["compat=la3dm"]));
    let s = mlmap_cli::summary::summarize(&map, None);
    assert!(within(s.cells as f64, 250_048.0, 0.005), "unpruned cells {}", s.cells);
    assert!(within(s.states.unknown as f64, 150_653.0, 0.02), "unknown {}", s.states.unknown);

    let (layer, grid) = map.layer("occupancy").unwrap();
    let mut by_state = std::collections::BTreeMap::new();
    let mut by_size = [0usize; 3];
    for (_, data) in grid.iter() {
        let states: Vec<CellState> = data.cells().map(|c| layer.value(Some(&c)).state).collect();
        for (st, size) in prune_block(&states) {
            *by_state.entry(format!("{st:?}")).or_insert(0usize) += 1;
            by_size[size] += 1;
        }
    }
    let leaves: usize = by_size.iter().sum();
    eprintln!("pruned: {leaves} leaves, by size {by_size:?}, by state {by_state:?}");
    assert!(within(leaves as f64, 200_292.0, 0.02), "pruned leaves {leaves}");
    assert!(within(by_state["Occupied"] as f64, 19_160.0, 0.05), "{by_state:?}");
    assert!(within(by_state["Free"] as f64, 30_479.0, 0.10), "{by_state:?}");
}
