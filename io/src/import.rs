//! Reading OctoMap `.bt` / `.ot` files as ground-truth maps.
//!
//! A truth map is the set of cells of the file's finest resolution that the
//! tree knows, each occupied (occupancy > 0.5) or free: pruned leaves are
//! expanded to their voxels. OctoMap's voxel `k` (key `k + 2^15`) covers
//! `[k·res, (k+1)·res)`, the same interval as mlmap's cell `k` at the same
//! resolution, so the indices below are mlmap cell indices when the
//! resolutions agree.

use std::path::Path;

use anyhow::{Context, Result};
use octomap_bridge::{AnyTree, Leaf};

/// The most cells a truth map may expand to (about 1.6 GB).
pub const MAX_TRUTH_CELLS: usize = 1 << 27;

/// The known cells of an OctoMap tree at its finest resolution.
#[derive(Clone, Debug)]
pub struct TruthMap {
    pub resolution: f64,
    /// Cell index (floor(coordinate / resolution) per axis) and whether it is occupied, sorted.
    pub cells: Vec<([i32; 3], bool)>,
}

impl TruthMap {
    /// Reads a `.bt` or `.ot` file (recognised by its contents).
    pub fn read(path: &Path) -> Result<TruthMap> {
        let tree = AnyTree::read(path).with_context(|| format!("cannot import {}", path.display()))?;
        let (resolution, leaves) = match &tree {
            AnyTree::OcTree(t) => (t.resolution(), t.leaves()?),
            AnyTree::ColorOcTree(t) => (t.resolution(), t.leaves()?),
        };
        TruthMap::from_leaves(resolution, &leaves).with_context(|| format!("cannot import {}", path.display()))
    }

    /// Expands leaves (of any depth) to the voxels of `resolution`; a tree
    /// whose pruned leaves stand for more than [`MAX_TRUTH_CELLS`] voxels is an
    /// error (a few bytes of `.bt` can describe 8 × 32768³ of them).
    pub fn from_leaves(resolution: f64, leaves: &[Leaf]) -> Result<TruthMap> {
        let voxels = leaves.iter().map(|l| (l.size / resolution).round().max(1.0).powi(3)).sum::<f64>();
        if voxels > MAX_TRUTH_CELLS as f64 {
            anyhow::bail!(
                "its {} leaves expand to {voxels:.3e} cells of {resolution} m, more than {MAX_TRUTH_CELLS} \
                 (a truth map must be known cell by cell)",
                leaves.len()
            );
        }
        let mut cells = Vec::with_capacity(voxels as usize);
        for leaf in leaves {
            let n = (leaf.size / resolution).round().max(1.0) as i32;
            let lo = |c: f64| ((c - leaf.size / 2.0) / resolution).round() as i32;
            let (x0, y0, z0) = (lo(leaf.x), lo(leaf.y), lo(leaf.z));
            let occupied = leaf.occupancy() > 0.5;
            for dz in 0..n {
                for dy in 0..n {
                    for dx in 0..n {
                        cells.push(([x0 + dx, y0 + dy, z0 + dz], occupied));
                    }
                }
            }
        }
        cells.sort_unstable_by_key(|(c, _)| *c);
        cells.dedup_by_key(|(c, _)| *c);
        Ok(TruthMap { resolution, cells })
    }

    /// Centre of a cell, `(k + ½)·res` per axis.
    pub fn center(&self, c: [i32; 3]) -> [f64; 3] {
        let f = |k: i32| (k as f64 + 0.5) * self.resolution;
        [f(c[0]), f(c[1]), f(c[2])]
    }

    pub fn occupied(&self) -> usize {
        self.cells.iter().filter(|(_, o)| *o).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leaf(size: f64, depth: u8) -> Leaf {
        Leaf { x: size / 2.0, y: size / 2.0, z: size / 2.0, size, depth, log_odds: 2.0, color: None }
    }

    #[test]
    fn pruned_leaves_expand_unless_they_stand_for_too_many_cells() {
        let t = TruthMap::from_leaves(0.1, &[leaf(0.2, 15), leaf(0.1, 16)]).unwrap();
        assert_eq!(t.cells.len(), 8, "a 2×2×2 leaf and a voxel inside it");
        assert_eq!(t.occupied(), 8);
        // Eight leaves just under the root: 8 × 32768³ cells, from a 2-byte .bt body.
        let huge: Vec<Leaf> = (0..8).map(|_| leaf(0.1 * 32768.0, 1)).collect();
        let e = TruthMap::from_leaves(0.1, &huge).unwrap_err().to_string();
        assert!(e.contains("8 leaves") && e.contains("more than"), "{e}");
    }
}
