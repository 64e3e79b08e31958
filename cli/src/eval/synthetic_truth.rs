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
//!
//! With moving objects (`synthetic.moving`) the truth is the world at the end
//! of the run: the static surfaces and the cells the objects fill at the last
//! frame are OCCUPIED; a cell an object filled only earlier is FREE. A ray that
//! hit an object ends there, so a cell behind it is observable only through
//! other lines of sight. The *swept* cells are the FREE truth cells that an
//! object filled at some frame (its box overlaps the cell, or one of its
//! returns lies in it) and that a line of sight of a later frame crossed:
//! the places a map had evidence of the object and then of the free space it
//! left. A map that still calls one OCCUPIED keeps a ghost of the object.

use std::collections::{HashMap, HashSet};

use mlmap_io::import::TruthMap;
use mlmap_sim::{MovingObject, SyntheticWorld};
use rayon::prelude::*;

/// Cell indices, as the truth lists them.
type Cells = Vec<[i32; 3]>;

/// The truth of a synthetic run at the end of it.
pub struct SyntheticTruth {
    pub map: TruthMap,
    /// The swept cells, sorted (see the module documentation); `None` in a
    /// world without moving objects.
    pub swept: Option<Cells>,
}

/// What one frame tells about the lattice.
struct FrameCells {
    /// Crossed by a line of sight to a return (sorted, each once).
    seen: Cells,
    /// Holding a return on the static scene.
    static_hits: Cells,
    /// Filled by a moving object at this frame (sorted, each once).
    filled: Cells,
}

/// The truth cells of `world`'s run at `resolution` (m).
pub fn synthetic_truth(world: &SyntheticWorld, resolution: f64, progress: impl Fn() + Sync) -> SyntheticTruth {
    let cell = |p: [f64; 3]| p.map(|v| (v / resolution).floor() as i32);
    let mut occupied: HashSet<[i32; 3]> =
        world.surface_samples(resolution / 2.0).iter().map(|(p, _)| cell(p.map(f64::from))).collect();
    let frames: Vec<FrameCells> = (0..world.len())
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
            let (mut static_hits, mut filled) = (Vec::new(), Vec::new());
            for (&p, &moving) in frame.surface_points.iter().zip(&frame.on_moving_object) {
                let list = if moving { &mut filled } else { &mut static_hits };
                list.push(cell(p));
            }
            for object in world.moving_objects(i) {
                filled_cells(&object, resolution, |c| filled.push(c));
            }
            filled.sort_unstable();
            filled.dedup();
            progress();
            FrameCells { seen, static_hits, filled }
        })
        .collect();
    for f in &frames {
        occupied.extend(&f.static_hits);
    }
    if let Some(last) = frames.last() {
        occupied.extend(&last.filled);
    }
    let swept = world.has_moving_objects().then(|| swept_cells(&frames, &occupied));
    let mut seen: Cells = frames.into_iter().flat_map(|f| f.seen).collect();
    seen.sort_unstable();
    seen.dedup();
    let map = TruthMap { resolution, cells: seen.into_iter().map(|c| (c, occupied.contains(&c))).collect() };
    SyntheticTruth { map, swept }
}

/// Calls `visit` for every cell of the lattice whose interior the object's box shares.
fn filled_cells(object: &MovingObject, res: f64, mut visit: impl FnMut([i32; 3])) {
    let (lo, hi) = object.bounds();
    let (first, last) = (lo.map(|v| (v / res).floor() as i32), hi.map(|v| (v / res).floor() as i32));
    for x in first[0]..=last[0] {
        for y in first[1]..=last[1] {
            for z in first[2]..=last[2] {
                let c = [x, y, z];
                let corner = |k: i32| c.map(|v| (v + k) as f64 * res);
                if object.overlaps_box(corner(0), corner(1)) {
                    visit(c);
                }
            }
        }
    }
}

/// The FREE cells a moving object filled at some frame and a line of sight
/// crossed at a later one, sorted.
fn swept_cells(frames: &[FrameCells], occupied: &HashSet<[i32; 3]>) -> Cells {
    let mut last_filled: HashMap<[i32; 3], usize> = HashMap::new();
    for (i, f) in frames.iter().enumerate() {
        for &c in &f.filled {
            last_filled.insert(c, i);
        }
    }
    let last_filled = &last_filled;
    let mut swept: Cells = frames
        .par_iter()
        .enumerate()
        .flat_map_iter(|(i, f)| {
            f.seen.iter().copied().filter(move |c| last_filled.get(c).is_some_and(|&filled| filled < i))
        })
        .filter(|c| !occupied.contains(c))
        .collect();
    swept.sort_unstable();
    swept.dedup();
    swept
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
        let SyntheticTruth { map: truth, swept } = synthetic_truth(&world, 0.2, || {});
        assert!(swept.is_none(), "nothing moves in the default world");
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

    #[test]
    fn with_moving_objects_the_truth_is_the_world_at_the_last_frame() {
        let mut config = mlmap_sim::SyntheticConfig {
            scans: 4,
            lidar: mlmap_sim::LidarConfig { beams: 16, azimuth_steps: 256, ..Default::default() },
            ..Default::default()
        };
        config.moving.cars = 6;
        config.moving.pedestrians = 8;
        let world = SyntheticWorld::generate(&config).unwrap();
        let res = 0.2;
        let SyntheticTruth { map, swept } = synthetic_truth(&world, res, || {});
        let swept = swept.expect("objects move");
        assert!(swept.len() > 100, "{} swept cells", swept.len());
        let find = |c: [i32; 3]| map.cells.binary_search_by(|(k, _)| k.cmp(&c)).map(|i| map.cells[i].1);
        let last = world.len() - 1;
        // Whether an object at frame `f` shares the cell's interior (`hair` 0),
        // or touches it (a return on a cell face fills the cell too).
        let filled_at = |c: [i32; 3], f: usize, hair: f64| {
            let (lo, hi) = (c.map(|v| v as f64 * res - hair), c.map(|v| (v + 1) as f64 * res + hair));
            world.moving_objects(f).iter().any(|o| o.overlaps_box(lo, hi))
        };
        for &c in swept.iter().step_by(7) {
            assert_eq!(find(c), Ok(false), "a swept cell is a FREE truth cell: {c:?}");
            assert!(!filled_at(c, last, 0.0), "nothing fills it at the end: {c:?}");
            assert!((0..last).any(|f| filled_at(c, f, 1e-9)), "an object filled it earlier: {c:?}");
        }
        // Where the objects are at the end is OCCUPIED; where they were only
        // at the start, away from static surfaces, is FREE.
        let cell = |p: [f64; 3]| p.map(|v| (v / res).floor() as i32);
        let on_objects = |i: usize| -> Vec<[i32; 3]> {
            let frame = world.lidar(i);
            frame
                .surface_points
                .iter()
                .zip(&frame.on_moving_object)
                .filter(|(_, m)| **m)
                .map(|(p, _)| cell(*p))
                .collect()
        };
        let at_end = on_objects(last);
        assert!(!at_end.is_empty() && at_end.iter().all(|&c| find(c) == Ok(true)));
        let surfaces: HashSet<[i32; 3]> =
            world.surface_samples(res / 2.0).iter().map(|(p, _)| cell(p.map(f64::from))).collect();
        let mut freed = 0;
        for c in on_objects(0) {
            if filled_at(c, last, 0.0) {
                assert_eq!(find(c), Ok(true), "{c:?} is filled at the end");
            } else if !surfaces.contains(&c) && !filled_at(c, last, 1e-9) {
                assert_eq!(find(c), Ok(false), "{c:?} was filled at the start only");
                freed += 1;
            }
        }
        assert!(freed > 50, "{freed} cells of first-frame object returns are free at the end");
    }
}
