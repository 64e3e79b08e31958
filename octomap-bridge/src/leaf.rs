//! Reading out every leaf of a tree in one pass.

use crate::error::Error;
use crate::ffi;
use crate::kind::TreeKind;
use crate::tree::Tree;

/// One leaf of a tree: a cube of edge `size` centred on `(x, y, z)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leaf {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    /// Edge length in metres: the resolution times 2^(16 - depth).
    pub size: f64,
    /// 16 for a single voxel, less for a pruned (merged) leaf.
    pub depth: u8,
    pub log_odds: f32,
    /// The stored colour of a [`ColorOcTree`](crate::ColorOcTree) leaf (OctoMap's default
    /// is white, 255 255 255); `None` for an [`OcTree`](crate::OcTree).
    pub color: Option<[u8; 3]>,
}

impl Leaf {
    /// Occupancy probability, as OctoMap computes it from the log-odds.
    pub fn occupancy(&self) -> f64 {
        1.0 - 1.0 / (1.0 + f64::from(self.log_odds).exp())
    }
}

impl<K: TreeKind> Tree<K> {
    /// Every leaf in liboctomap's depth-first order. One call across the FFI returns all
    /// of them as columns, so this stays fast for hundreds of thousands of leaves.
    pub fn leaves(&self) -> Result<Vec<Leaf>, Error> {
        let table =
            ffi::collect_leaves(self.native()).map_err(|exception| Error::octomap("collecting leaves", exception))?;
        let centers = table.centers().chunks_exact(3);
        let colors = table.colors().chunks_exact(3);
        let mut colors = colors.map(|rgb| [rgb[0], rgb[1], rgb[2]]);
        let leaves = centers
            .zip(table.sizes())
            .zip(table.depths())
            .zip(table.log_odds())
            .map(|(((center, &size), &depth), &log_odds)| Leaf {
                x: f64::from(center[0]),
                y: f64::from(center[1]),
                z: f64::from(center[2]),
                size,
                depth,
                log_odds,
                color: if K::COLORED { colors.next() } else { None },
            })
            .collect();
        Ok(leaves)
    }
}
