//! A map in bounded memory ([`Spill`]): before each scan, the blocks near the
//! sensor come back to RAM and those beyond the radius leave it. Saving
//! (`file::write_to`) and queries ([`Map::value_at`]) see every block.

use crate::compat::Compat;
use crate::error::{MapError, Result};
use crate::file::{decode_block, encode_block};
use crate::geometry::BlockKey;
use crate::grid::{CellStats, LayerGrid};
use crate::map::Map;
use crate::spill::{within, Evicted, Spill};

/// What one [`Map::keep_near`] moved.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct KeepReport {
    pub restored: usize,
    pub evicted: usize,
}

impl Map {
    /// How far from its sensor a scan may change the map: `max_range`, the
    /// kernel and a block's diagonal (`None` without a `max_range`, or under
    /// `compat: la3dm`, whose traversability input ignores it).
    pub fn scan_reach(&self) -> Option<f64> {
        let p = self.params();
        (p.prepare.max_range > 0.0 && p.compat() == Compat::Exact)
            .then(|| p.prepare.max_range + p.kernel.ell + 3f64.sqrt() * p.geometry.block_size())
    }

    /// Keeps only the blocks within `spill`'s radius of the sensor in RAM from
    /// now on. The radius must cover every block a scan can change, or a block
    /// would be re-created empty beside its spilled copy.
    pub fn bound_memory(&mut self, spill: Spill) -> Result<()> {
        let Some(reach) = self.scan_reach() else {
            return Err(MapError::param(
                "memory_radius",
                "needs a positive max_range and compat: exact (a scan's reach must be bounded)",
            ));
        };
        if spill.radius() < reach {
            return Err(MapError::param(
                "memory_radius",
                format!(
                    "{} m is shorter than a scan's reach, {reach:.2} m (max_range + ell + a block's diagonal)",
                    spill.radius()
                ),
            ));
        }
        let mut spill = spill;
        spill.for_layers(self.layer_names().len());
        self.set_spill(spill);
        Ok(())
    }

    /// Restores the spilled blocks within the radius of `center` (the next
    /// scan's sensor) and spills, or drops, every block beyond it.
    pub(crate) fn keep_near(&mut self, center: [f64; 3]) -> Result<KeepReport> {
        let geometry = *self.geometry();
        let mut spill = self.take_spill().expect("bounded memory");
        let result = move_blocks(self.grids_mut(), &mut spill, center, &geometry);
        self.set_spill(spill);
        result
    }

    /// A spilled cell's statistics (decoded from the spill file).
    pub(crate) fn spilled_cell(&self, layer: usize, key: BlockKey, local: usize) -> Option<CellStats> {
        let spill = self.spill()?;
        let bytes = spill.read(layer, key).ok()??;
        let (_, _, grids, _) = self.parts();
        let mut one = LayerGrid::new(grids[layer].channels(), grids[layer].cells_per_block());
        decode_block(&mut one, key, &bytes).ok()?;
        one.cell(key, local)
    }
}

fn move_blocks(
    grids: &mut [LayerGrid],
    spill: &mut Spill,
    center: [f64; 3],
    geometry: &crate::geometry::Geometry,
) -> Result<KeepReport> {
    let mut report = KeepReport::default();
    for (layer, key, bytes) in spill.take_near(center, geometry)? {
        decode_block(&mut grids[layer], key, &bytes)?;
        report.restored += 1;
    }
    let radius = spill.radius();
    for (layer, grid) in grids.iter_mut().enumerate() {
        let mut far: Vec<BlockKey> =
            grid.iter().map(|(k, _)| k).filter(|&k| !within(geometry, k, center, radius)).collect();
        far.sort_unstable();
        for key in far {
            let bytes = if spill.evicted() == Evicted::Spill { encode_block(grid, key) } else { Vec::new() };
            spill.put(layer, key, &bytes)?;
            grid.remove(key);
            report.evicted += 1;
        }
    }
    spill.count(report);
    Ok(report)
}
