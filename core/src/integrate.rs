//! Sparse kernel integration: the per-scan sums `Σ_i k(|x − x_i|)·payload_i`
//! for every cell `x` that a training point reaches, folded into a layer grid.
//!
//! Work is grouped by target block; each block is updated by one task, with
//! its points in increasing index order, so the result is bit-identical for
//! any number of threads.

use rayon::prelude::*;

use crate::geometry::{BlockCoord, BlockKey, Geometry};
use crate::grid::LayerGrid;
use crate::kernel::KernelTable;

/// Which (point, cell) pairs contribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Support {
    /// Every point within `ell` of a cell centre, once. Only blocks that get
    /// evidence are allocated.
    Exact,
    /// LA3DM: a point reaches only the cells of its own block(s) (closed
    /// boxes: a point on a face is in both blocks) and their 6 face
    /// neighbours; every such block is allocated, evidence or not.
    La3dm,
}

/// What one integration did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct IntegrateReport {
    pub pairs: usize,
    pub blocks_touched: usize,
    pub blocks_created: usize,
}

/// Squared distance with the one association every caller uses, so the sparse
/// loops and brute-force checks agree to the bit.
#[inline(always)]
pub fn dist_sq(dx: f32, dy: f32, dz: f32) -> f32 {
    (dz * dz + dy * dy) + dx * dx
}

const FACE_OFFSETS: [[i32; 3]; 7] = [
    [0, 0, 0],
    [-1, 0, 0],
    [1, 0, 0],
    [0, -1, 0],
    [0, 1, 0],
    [0, 0, -1],
    [0, 0, 1],
];

struct Reach<'a> {
    geometry: &'a Geometry,
    table: &'a KernelTable,
    ell: f64,
}

impl Reach<'_> {
    /// Conservative lattice range of cells a point may reach on one axis.
    fn cell_range(&self, v: f32) -> (i32, i32) {
        let r = self.geometry.resolution();
        let lo = ((v as f64 - self.ell) / r).floor() as i32 - 1;
        let hi = ((v as f64 + self.ell) / r).floor() as i32 + 1;
        (lo, hi)
    }

    /// Smallest squared axis offset from `v` to a cell centre of the block range `[first, first+n)`.
    fn nearest_axis_sq(&self, v: f32, first: i32, n: i32) -> f32 {
        let m = (v as f64 / self.geometry.resolution()).floor() as i32;
        let mut best = f32::INFINITY;
        for c in [m - 1, m, m + 1] {
            let c = c.clamp(first, first + n - 1);
            let d = self.geometry.center_f32(c) - v;
            best = best.min(d * d);
        }
        best
    }

    fn exact_targets(&self, p: [f32; 3], out: &mut Vec<BlockKey>) {
        let g = self.geometry;
        let n = g.cells_per_axis();
        let mut lo = [0i32; 3];
        let mut hi = [0i32; 3];
        for a in 0..3 {
            let (cl, ch) = self.cell_range(p[a]);
            lo[a] = (cl + n / 2).div_euclid(n);
            hi[a] = (ch + n / 2).div_euclid(n);
        }
        for bz in lo[2]..=hi[2] {
            for by in lo[1]..=hi[1] {
                for bx in lo[0]..=hi[0] {
                    let b = BlockCoord([bx, by, bz]);
                    let f = g.first_cell(b);
                    let dx = self.nearest_axis_sq(p[0], f[0], n);
                    let dy = self.nearest_axis_sq(p[1], f[1], n);
                    let dz = self.nearest_axis_sq(p[2], f[2], n);
                    // The same test the fold applies to that nearest cell: some cell gets k > 0.
                    if self.table.at_sq((dz + dy) + dx) > 0.0 {
                        out.push(b.key());
                    }
                }
            }
        }
    }

    fn la3dm_targets(&self, p: [f32; 3], out: &mut Vec<BlockKey>) {
        let base = self.geometry.la3dm_block_of(p);
        let s = self.geometry.block_size() as f32;
        // Closed boxes: a point exactly on a face also belongs to the neighbour.
        let mut choices: [Vec<i32>; 3] = Default::default();
        for a in 0..3 {
            let c = base.0[a] as f32 * s;
            choices[a].push(0);
            if p[a] == c - s / 2.0 {
                choices[a].push(-1);
            }
            if p[a] == c + s / 2.0 {
                choices[a].push(1);
            }
        }
        for &dz in &choices[2] {
            for &dy in &choices[1] {
                for &dx in &choices[0] {
                    let member = base.offset([dx, dy, dz]);
                    for o in FACE_OFFSETS {
                        out.push(member.offset(o).key());
                    }
                }
            }
        }
    }
}

/// Accumulates kernel-weighted evidence of `positions` into `grid`.
///
/// `accumulate(cell_stats, point_index, k)` is called for every pair with
/// `k > 0`, in increasing point order per cell.
pub fn integrate<F>(
    grid: &mut LayerGrid,
    geometry: &Geometry,
    table: &KernelTable,
    support: Support,
    positions: &[[f32; 3]],
    accumulate: F,
) -> IntegrateReport
where
    F: Fn(&mut [f32], usize, f32) + Sync,
{
    if positions.is_empty() {
        return IntegrateReport::default();
    }
    let reach = Reach {
        geometry,
        table,
        ell: (table.support_sq() as f64).sqrt(),
    };

    // 1. (target block, point) pairs.
    let pairs: Vec<(BlockKey, u32)> = positions
        .par_iter()
        .enumerate()
        .flat_map_iter(|(i, &p)| {
            let mut t = Vec::with_capacity(8);
            match support {
                Support::Exact => reach.exact_targets(p, &mut t),
                Support::La3dm => reach.la3dm_targets(p, &mut t),
            }
            t.into_iter().map(move |k| (k, i as u32))
        })
        .collect();

    // 2. Blocks: allocate the missing ones in key order (deterministic slots).
    let before = grid.len();
    let mut missing: Vec<BlockKey> = pairs
        .par_iter()
        .filter(|(k, _)| !grid.contains(*k))
        .map(|(k, _)| *k)
        .collect();
    missing.par_sort_unstable();
    missing.dedup();
    for k in &missing {
        grid.slot_or_insert(*k);
    }
    let mut packed: Vec<u64> = {
        let g = &*grid;
        pairs
            .par_iter()
            .map(|&(k, i)| (slot_of(g, k) as u64) << 32 | i as u64)
            .collect()
    };
    drop(pairs);
    packed.par_sort_unstable();

    // 3. Group by block and fold each block on its own task.
    let mut group_slots = Vec::new();
    let mut group_starts = Vec::new();
    for (i, &v) in packed.iter().enumerate() {
        let s = (v >> 32) as u32;
        if group_slots.last() != Some(&s) {
            group_slots.push(s);
            group_starts.push(i);
        }
    }
    group_starts.push(packed.len());
    let coords: Vec<BlockCoord> = group_slots
        .iter()
        .map(|&s| grid.key_of_slot(s).coord())
        .collect();
    let channels = grid.channels();
    let views = grid.slots_mut(&group_slots);
    let work: Vec<(usize, &mut [f32])> = views.into_iter().enumerate().collect();
    work.into_par_iter().for_each(|(g, data)| {
        let points = &packed[group_starts[g]..group_starts[g + 1]];
        fold_block(
            geometry,
            table,
            &reach,
            coords[g],
            channels,
            data,
            points,
            positions,
            &accumulate,
        );
    });

    IntegrateReport {
        pairs: packed.len(),
        blocks_touched: group_slots.len(),
        blocks_created: grid.len() - before,
    }
}

fn slot_of(grid: &LayerGrid, key: BlockKey) -> u32 {
    // Every key was inserted in step 2.
    grid.slot(key)
        .expect("target block allocated before folding")
}

#[allow(clippy::too_many_arguments)]
fn fold_block<F>(
    geometry: &Geometry,
    table: &KernelTable,
    reach: &Reach,
    block: BlockCoord,
    channels: usize,
    data: &mut [f32],
    points: &[u64],
    positions: &[[f32; 3]],
    accumulate: &F,
) where
    F: Fn(&mut [f32], usize, f32),
{
    let n = geometry.cells_per_axis();
    let first = geometry.first_cell(block);
    let centres: [Vec<f32>; 3] =
        std::array::from_fn(|a| (0..n).map(|l| geometry.center_f32(first[a] + l)).collect());
    let ell_sq = table.support_sq();
    let nu = n as usize;
    for &packed in points {
        let i = (packed & 0xFFFF_FFFF) as usize;
        let p = positions[i];
        let mut lo = [0usize; 3];
        let mut hi = [0usize; 3];
        let mut empty = false;
        for a in 0..3 {
            let (cl, ch) = reach.cell_range(p[a]);
            let l = (cl - first[a]).max(0);
            let h = (ch - first[a]).min(n - 1);
            empty |= l > h;
            lo[a] = l as usize;
            hi[a] = h.max(0) as usize;
        }
        if empty {
            continue;
        }
        for lz in lo[2]..=hi[2] {
            let dz = centres[2][lz] - p[2];
            if dz * dz >= ell_sq {
                continue;
            }
            for ly in lo[1]..=hi[1] {
                let dy = centres[1][ly] - p[1];
                if dz * dz + dy * dy >= ell_sq {
                    continue;
                }
                for lx in lo[0]..=hi[0] {
                    let dx = centres[0][lx] - p[0];
                    let k = table.at_sq(dist_sq(dx, dy, dz));
                    if k > 0.0 {
                        let cell = lx + ly * nu + lz * nu * nu;
                        accumulate(&mut data[cell * channels..(cell + 1) * channels], i, k);
                    }
                }
            }
        }
    }
}
