//! Exact occupancy truth of the synthetic world on a lattice of `resolution`
//! (cell `c` spans `[c·res, (c+1)·res)` per axis, as in a map and an OcTree).
//!
//! A cell is *observable* when the line of sight from a LiDAR pose of the run
//! to a surface point that pose's sensor hit (its noiseless return) passes
//! through it; rays that hit nothing within range are left out. An observable
//! cell is OCCUPIED when a surface of the world passes through it (a surface
//! sample at half the cell size, or a return, lies in it) and FREE otherwise.
//! Only observable cells are truth cells, so the unknown share is over what
//! the sensor could have seen.

use std::collections::HashSet;

use mlmap_io::import::TruthMap;
use mlmap_sim::SyntheticWorld;
use rayon::prelude::*;

/// Cell indices, as the truth lists them.
type Cells = Vec<[i32; 3]>;

/// The truth cells of `world`'s run at `resolution` (m).
pub fn synthetic_truth(world: &SyntheticWorld, resolution: f64, progress: impl Fn() + Sync) -> TruthMap {
    let cell = |p: [f64; 3]| p.map(|v| (v / resolution).floor() as i32);
    let mut occupied: HashSet<[i32; 3]> =
        world.surface_samples(resolution / 2.0).iter().map(|(p, _)| cell(p.map(f64::from))).collect();
    let frames: Vec<(Cells, Cells)> = (0..world.len())
        .into_par_iter()
        .map(|i| {
            let frame = world.lidar(i);
            let origin = frame.scan.origin;
            let mut seen = Vec::new();
            for &p in &frame.surface_points {
                traverse(origin, p, resolution, |c| seen.push(c));
            }
            seen.sort_unstable();
            seen.dedup();
            progress();
            (seen, frame.surface_points.iter().map(|&p| cell(p)).collect())
        })
        .collect();
    let mut seen: Cells = Vec::new();
    for (cells, hits) in frames {
        seen.extend(cells);
        occupied.extend(hits);
    }
    seen.sort_unstable();
    seen.dedup();
    TruthMap { resolution, cells: seen.into_iter().map(|c| (c, occupied.contains(&c))).collect() }
}

/// Calls `visit` for every cell the segment `from` → `to` passes through, the
/// end cell included (Amanatides–Woo).
fn traverse(from: [f64; 3], to: [f64; 3], res: f64, mut visit: impl FnMut([i32; 3])) {
    let cell = |p: [f64; 3]| p.map(|v| (v / res).floor() as i32);
    let (mut c, end) = (cell(from), cell(to));
    let d = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
    let (mut t_max, mut t_delta, mut step) = ([f64::INFINITY; 3], [f64::INFINITY; 3], [0i32; 3]);
    for a in 0..3 {
        if d[a] > 0.0 {
            step[a] = 1;
            t_max[a] = ((c[a] as f64 + 1.0) * res - from[a]) / d[a];
            t_delta[a] = res / d[a];
        } else if d[a] < 0.0 {
            step[a] = -1;
            t_max[a] = (c[a] as f64 * res - from[a]) / d[a];
            t_delta[a] = -res / d[a];
        }
    }
    // Only axes still short of the end cell step, so rounding cannot overshoot
    // and the walk ends in the end cell after one step per boundary crossed.
    visit(c);
    while c != end {
        let a = (0..3).filter(|&a| c[a] != end[a]).min_by(|&i, &j| t_max[i].total_cmp(&t_max[j])).expect("an axis");
        c[a] += step[a];
        t_max[a] += t_delta[a];
        visit(c);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_segment_visits_each_cell_it_crosses_once_and_ends_in_its_end_cell() {
        let mut cells = Vec::new();
        traverse([0.05, 0.05, 0.05], [0.35, 0.15, 0.05], 0.1, |c| cells.push(c));
        assert_eq!(cells.first(), Some(&[0, 0, 0]));
        assert_eq!(cells.last(), Some(&[3, 1, 0]));
        assert_eq!(cells.len(), 5, "3 steps in x and 1 in y: {cells:?}");
        for w in cells.windows(2) {
            let moved: i32 = (0..3).map(|a| (w[1][a] - w[0][a]).abs()).sum();
            assert_eq!(moved, 1, "face neighbours: {cells:?}");
        }
        let mut one = Vec::new();
        traverse([0.01, 0.01, 0.01], [0.02, 0.03, 0.04], 0.1, |c| one.push(c));
        assert_eq!(one, vec![[0, 0, 0]]);
    }

    #[test]
    fn the_truth_of_a_small_run_sees_surfaces_and_the_air_before_them() {
        let config = mlmap_sim::SyntheticConfig {
            scans: 2,
            lidar: mlmap_sim::LidarConfig { beams: 16, azimuth_steps: 256, ..Default::default() },
            ..Default::default()
        };
        let world = SyntheticWorld::generate(&config).unwrap();
        let truth = synthetic_truth(&world, 0.2, || {});
        let occupied = truth.cells.iter().filter(|(_, o)| *o).count();
        let free = truth.cells.len() - occupied;
        assert!(occupied > 1000 && free > 10 * occupied, "{occupied} occupied, {free} free");
        assert!(truth.cells.windows(2).all(|w| w[0].0 < w[1].0), "sorted, each cell once");
        // Every return's cell is an occupied truth cell; the sensor's own cell is free air.
        let frame = world.lidar(1);
        let find = |c: [i32; 3]| truth.cells.binary_search_by(|(k, _)| k.cmp(&c)).map(|i| truth.cells[i].1);
        for p in frame.surface_points.iter().step_by(97) {
            assert_eq!(find(p.map(|v| (v / 0.2).floor() as i32)), Ok(true), "return at {p:?}");
        }
        assert_eq!(find(frame.scan.origin.map(|v| (v / 0.2).floor() as i32)), Ok(false));
    }
}
