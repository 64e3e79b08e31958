//! Which blocks and cells a training point's kernel reaches: the target blocks
//! a plan groups points by, and the cell ranges a fold loops over.

use crate::geometry::{floor_i64, BlockCoord, BlockKey, Geometry};
use crate::kernel::KernelTable;

const FACE_OFFSETS: [[i32; 3]; 7] = [[0, 0, 0], [-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], [0, 0, -1], [0, 0, 1]];

/// Slack (in cells) on analytically computed cell ranges; the `k > 0` test decides.
const RANGE_SLACK: f64 = 1e-4;
/// Most blocks a point's support may span per axis; [`check_support`] enforces it.
pub const MAX_BLOCKS_PER_AXIS: usize = 32;

/// Whether a kernel of length scale `ell` fits the per-axis block budget of the sparse loops.
pub fn check_support(geometry: &Geometry, ell: f64) -> bool {
    2.0 * ell / geometry.block_size() + 3.0 <= MAX_BLOCKS_PER_AXIS as f64
}

/// A kernel table's support on a geometry's lattice.
pub(super) struct Reach<'a> {
    pub(super) geometry: &'a Geometry,
    pub(super) table: &'a KernelTable,
    /// Support radius in cells.
    pub(super) radius_cells: f64,
    inv_res: f64,
}

impl<'a> Reach<'a> {
    pub(super) fn new(geometry: &'a Geometry, table: &'a KernelTable) -> Self {
        let inv_res = 1.0 / geometry.resolution();
        Reach { geometry, table, radius_cells: (table.support_sq() as f64).sqrt() * inv_res, inv_res }
    }

    /// Lattice range of cells whose centre may lie within the support, on one axis.
    #[inline]
    pub(super) fn cell_range(&self, v: f32, radius_cells: f64) -> (i32, i32) {
        let u = v as f64 * self.inv_res - 0.5;
        let lo = floor_i64(u - radius_cells - RANGE_SLACK) + 1;
        let hi = floor_i64(u + radius_cells + RANGE_SLACK);
        (lo as i32, hi as i32)
    }

    /// Squared offset from `v` to the centre of cell `c`.
    #[inline]
    fn axis_sq(&self, v: f32, c: i32) -> f32 {
        let d = self.geometry.center_f32(c) - v;
        d * d
    }

    /// Blocks with at least one cell centre where the point's kernel is positive.
    pub(super) fn exact_targets(&self, p: [f32; 3], emit: &mut impl FnMut(BlockKey)) {
        let g = self.geometry;
        let n = g.cells_per_axis();
        let mut first = [0i32; 3];
        let mut count = [0usize; 3];
        let mut near = [[0f32; MAX_BLOCKS_PER_AXIS]; 3];
        for a in 0..3 {
            let (cl, ch) = self.cell_range(p[a], self.radius_cells);
            let (bl, bh) = (g.block_of_cell_axis(cl), g.block_of_cell_axis(ch));
            first[a] = bl;
            count[a] = (bh - bl + 1).clamp(0, MAX_BLOCKS_PER_AXIS as i32) as usize;
            // The nearest centre of a block is that of the point's cell `m`, clamped
            // to the block; m ± 1 as well, against rounding at cell faces.
            let m = floor_i64(p[a] as f64 * self.inv_res) as i32;
            let around = [m - 1, m, m + 1].map(|c| (c, self.axis_sq(p[a], c)));
            for j in 0..count[a] {
                let lo = (bl + j as i32) * n - n / 2;
                let hi = lo + n - 1;
                near[a][j] = if m + 1 < lo {
                    self.axis_sq(p[a], lo)
                } else if m - 1 > hi {
                    self.axis_sq(p[a], hi)
                } else {
                    // Clamping m - 1 .. m + 1 to [lo, hi] only yields cells among them.
                    around.iter().filter(|(c, _)| (lo..=hi).contains(c)).fold(f32::INFINITY, |b, &(_, d)| b.min(d))
                };
            }
        }
        for z in 0..count[2] {
            for y in 0..count[1] {
                let zy = near[2][z] + near[1][y];
                for x in 0..count[0] {
                    if self.table.positive_sq(zy + near[0][x]) {
                        let b = BlockCoord([first[0] + x as i32, first[1] + y as i32, first[2] + z as i32]);
                        emit(b.key());
                    }
                }
            }
        }
    }

    pub(super) fn la3dm_targets(&self, p: [f32; 3], emit: &mut impl FnMut(BlockKey)) {
        let base = self.geometry.la3dm_block_of(p);
        let s = self.geometry.block_size() as f32;
        // Closed boxes: a point exactly on a face also belongs to the neighbour.
        let mut choices = [[0i32; 3]; 3];
        let mut count = [1usize; 3];
        for a in 0..3 {
            let c = base.0[a] as f32 * s;
            if p[a] == c - s / 2.0 {
                choices[a][count[a]] = -1;
                count[a] += 1;
            }
            if p[a] == c + s / 2.0 {
                choices[a][count[a]] = 1;
                count[a] += 1;
            }
        }
        for &dz in &choices[2][..count[2]] {
            for &dy in &choices[1][..count[1]] {
                for &dx in &choices[0][..count[0]] {
                    let member = base.offset([dx, dy, dz]);
                    for o in FACE_OFFSETS {
                        emit(member.offset(o).key());
                    }
                }
            }
        }
    }
}
