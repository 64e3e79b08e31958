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
        Ok(TruthMap::from_leaves(resolution, &leaves))
    }

    /// Expands leaves (of any depth) to the voxels of `resolution`.
    pub fn from_leaves(resolution: f64, leaves: &[Leaf]) -> TruthMap {
        let mut cells = Vec::new();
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
        TruthMap { resolution, cells }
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
