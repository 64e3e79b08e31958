//! LA3DM-compatible geometry: the global cell lattice, blocks and their keys.
//!
//! Cells are `[m·res, (m+1)·res)` per axis. A block holds `n = 2^(block_depth−1)`
//! cells per axis and is centred on `S·Z³` with `S = n·res`, so block `b` holds
//! the cells `m` with `b·n − n/2 ≤ m < b·n + n/2`. Block keys pack the block
//! coordinate plus 524288 into 20 bits per axis, exactly as LA3DM does, so keys
//! round-trip with LA3DM tooling.

use serde::{Deserialize, Serialize};

use crate::error::{MapError, Result};

/// Offset added to a block coordinate before packing (LA3DM's 2^19).
pub const KEY_OFFSET: i64 = 524_288;
const KEY_BITS: u32 = 20;
const KEY_MASK: u64 = (1 << KEY_BITS) - 1;

/// `floor(x)` as an integer without a libm call (the x86-64 baseline has no
/// rounding instruction). Saturates outside the `i64` range.
#[inline(always)]
pub fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    t - (x < t as f64) as i64
}

/// Global integer cell coordinate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct CellIndex(pub [i32; 3]);

/// Integer block coordinate: the block centred on `S·(x, y, z)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BlockCoord(pub [i32; 3]);

/// LA3DM block key: `(x+524288) << 40 | (y+524288) << 20 | (z+524288)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct BlockKey(pub u64);

impl BlockCoord {
    pub fn key(self) -> BlockKey {
        let f = |v: i32| (v as i64 + KEY_OFFSET) as u64 & KEY_MASK;
        BlockKey(f(self.0[0]) << (2 * KEY_BITS) | f(self.0[1]) << KEY_BITS | f(self.0[2]))
    }

    pub fn offset(self, d: [i32; 3]) -> BlockCoord {
        BlockCoord([self.0[0] + d[0], self.0[1] + d[1], self.0[2] + d[2]])
    }
}

impl BlockKey {
    pub fn coord(self) -> BlockCoord {
        let f = |v: u64| ((v & KEY_MASK) as i64 - KEY_OFFSET) as i32;
        BlockCoord([f(self.0 >> (2 * KEY_BITS)), f(self.0 >> KEY_BITS), f(self.0)])
    }
}

/// Resolution and block depth, with the derived lattice constants.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Geometry {
    resolution: f64,
    block_depth: u32,
}

impl Geometry {
    pub fn new(resolution: f64, block_depth: u32) -> Result<Self> {
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(MapError::param("resolution", format!("must be a positive number, got {resolution}")));
        }
        // bd = 1 would put block faces between cell centres; LA3DM needs S/2 to be a multiple of res.
        if !(2..=8).contains(&block_depth) {
            return Err(MapError::param("block_depth", format!("must be in 2..=8, got {block_depth}")));
        }
        Ok(Geometry { resolution, block_depth })
    }

    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    pub fn block_depth(&self) -> u32 {
        self.block_depth
    }

    /// Cells per block edge, `n = 2^(block_depth−1)`.
    pub fn cells_per_axis(&self) -> i32 {
        1 << (self.block_depth - 1)
    }

    /// The block along one axis that holds cell `m`: `floor((m + n/2) / n)`, as a
    /// shift (`n` is a power of two; an integer division costs tens of cycles).
    #[inline]
    pub fn block_of_cell_axis(&self, m: i32) -> i32 {
        (m + self.cells_per_axis() / 2) >> (self.block_depth - 1)
    }

    /// Cells per block, `n³`.
    pub fn cells_per_block(&self) -> usize {
        let n = self.cells_per_axis() as usize;
        n * n * n
    }

    /// Block edge length `S = n·res`.
    pub fn block_size(&self) -> f64 {
        self.cells_per_axis() as f64 * self.resolution
    }

    /// Largest |coordinate| in metres that has a key.
    pub fn limit_m(&self) -> f64 {
        (KEY_OFFSET as f64 - 1.0) * self.block_size()
    }

    /// The cell containing `p`, or an error if `p` is not finite or outside the key range.
    pub fn cell_of(&self, p: [f64; 3]) -> Result<CellIndex> {
        let limit = self.limit_m();
        if p.iter().any(|v| !v.is_finite() || v.abs() >= limit) {
            return Err(MapError::OutOfRange { x: p[0], y: p[1], z: p[2], limit_m: limit });
        }
        let m = |v: f64| floor_i64(v / self.resolution) as i32;
        Ok(CellIndex([m(p[0]), m(p[1]), m(p[2])]))
    }

    pub fn cell_of_f32(&self, p: [f32; 3]) -> Result<CellIndex> {
        self.cell_of([p[0] as f64, p[1] as f64, p[2] as f64])
    }

    /// Whether `p` has a key (finite and inside the range).
    pub fn in_range(&self, p: [f32; 3]) -> bool {
        let limit = self.limit_m();
        p.iter().all(|v| v.is_finite() && (*v as f64).abs() < limit)
    }

    /// Cell centre `(m + ½)·res`, computed in f64 and rounded once.
    pub fn cell_center(&self, c: CellIndex) -> [f64; 3] {
        let f = |m: i32| (m as f64 + 0.5) * self.resolution;
        [f(c.0[0]), f(c.0[1]), f(c.0[2])]
    }

    /// Cell-centre coordinate of lattice index `m` on one axis, as `f32`.
    #[inline]
    pub fn center_f32(&self, m: i32) -> f32 {
        ((m as f64 + 0.5) * self.resolution) as f32
    }

    /// The block holding a cell and the cell's linear index `x + y·n + z·n²` in it.
    #[inline]
    pub fn locate(&self, c: CellIndex) -> (BlockCoord, usize) {
        let n = self.cells_per_axis();
        let mut b = [0i32; 3];
        let mut l = [0usize; 3];
        for a in 0..3 {
            b[a] = self.block_of_cell_axis(c.0[a]);
            l[a] = ((c.0[a] + n / 2) & (n - 1)) as usize;
        }
        let n = n as usize;
        (BlockCoord(b), l[0] + l[1] * n + l[2] * n * n)
    }

    /// First cell index of a block on each axis.
    #[inline]
    pub fn first_cell(&self, b: BlockCoord) -> [i32; 3] {
        let n = self.cells_per_axis();
        [b.0[0] * n - n / 2, b.0[1] * n - n / 2, b.0[2] * n - n / 2]
    }

    /// The cell with linear index `i` inside block `b`.
    pub fn cell_in_block(&self, b: BlockCoord, i: usize) -> CellIndex {
        let n = self.cells_per_axis() as usize;
        let f = self.first_cell(b);
        CellIndex([f[0] + (i % n) as i32, f[1] + ((i / n) % n) as i32, f[2] + (i / (n * n)) as i32])
    }

    /// Block centre `S·b`.
    pub fn block_center(&self, b: BlockCoord) -> [f64; 3] {
        let s = self.block_size();
        [b.0[0] as f64 * s, b.0[1] as f64 * s, b.0[2] as f64 * s]
    }

    /// LA3DM's own point → block rule, kept for `compat: la3dm`: per axis
    /// `trunc(float(x / S) + 524288.5)` (the float quotient promoted to double).
    pub fn la3dm_block_of(&self, p: [f32; 3]) -> BlockCoord {
        let s = self.block_size() as f32;
        let f = |v: f32| (((v / s) as f64 + 0.5 + KEY_OFFSET as f64).trunc() as i64 - KEY_OFFSET) as i32;
        BlockCoord([f(p[0]), f(p[1]), f(p[2])])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_packing_round_trips_and_matches_la3dm_layout() {
        let b = BlockCoord([-3, 0, 7]);
        let k = b.key();
        assert_eq!(k.coord(), b);
        assert_eq!(k.0, ((524_285u64) << 40) | (524_288u64 << 20) | 524_295);
        assert_eq!(BlockCoord([-524_288, 524_287, 0]).key().coord(), BlockCoord([-524_288, 524_287, 0]));
    }

    #[test]
    fn cells_are_half_open_and_blocks_are_centred_on_the_lattice() {
        let g = Geometry::new(0.1, 3).unwrap();
        assert_eq!(g.cells_per_axis(), 4);
        assert!((g.block_size() - 0.4).abs() < 1e-12);
        assert_eq!(g.cell_of([0.0, 0.099, -0.001]).unwrap(), CellIndex([0, 0, -1]));
        // Block 0 holds cells -2..2, i.e. [-0.2, 0.2).
        let (b, i) = g.locate(CellIndex([-2, 1, 0]));
        assert_eq!(b, BlockCoord([0, 0, 0]));
        assert_eq!(i, 3 * 4 + 2 * 16);
        let (b, _) = g.locate(CellIndex([2, -3, 0]));
        assert_eq!(b, BlockCoord([1, -1, 0]));
        for i in 0..64 {
            let c = g.cell_in_block(BlockCoord([5, -2, 1]), i);
            assert_eq!(g.locate(c), (BlockCoord([5, -2, 1]), i));
        }
    }

    #[test]
    fn la3dm_block_rule_agrees_with_the_lattice_away_from_faces() {
        let g = Geometry::new(0.1, 3).unwrap();
        for p in [[0.13f32, -0.45, 3.01], [-7.77, 2.22, -0.01], [100.3, -55.5, 0.7]] {
            let c = g.cell_of_f32(p).unwrap();
            assert_eq!(g.la3dm_block_of(p), g.locate(c).0, "{p:?}");
        }
    }

    #[test]
    fn out_of_range_and_non_finite_points_are_errors() {
        let g = Geometry::new(0.1, 3).unwrap();
        assert!(g.cell_of([2.2e5, 0.0, 0.0]).is_err());
        assert!(g.cell_of([f64::NAN, 0.0, 0.0]).is_err());
        assert!(g.cell_of([2.0e5, 0.0, 0.0]).is_ok());
        assert!(Geometry::new(0.0, 3).is_err());
        assert!(Geometry::new(0.1, 1).is_err());
    }
}
