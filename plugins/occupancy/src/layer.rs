//! The occupancy layer as a map plugin.

use mlmap_core::{CellKind, CellValue, Compat, Folds, Layer, MapError, Posterior, PreparedScan, Result, UpdateContext};

use crate::params::OccupancyParams;
use crate::posterior::occupancy_value;
use crate::update::fold;

/// Beta occupancy layer.
pub struct OccupancyLayer {
    name: String,
    params: OccupancyParams,
    compat: Compat,
}

impl OccupancyLayer {
    pub fn new(name: &str, params: OccupancyParams, compat: Compat) -> Result<Self> {
        params.validate().map_err(|r| MapError::layer(name, r))?;
        Ok(OccupancyLayer { name: name.to_string(), params, compat })
    }
}

impl Layer for OccupancyLayer {
    fn name(&self) -> &str {
        &self.name
    }

    fn kind(&self) -> &'static str {
        "occupancy"
    }

    fn cell_kind(&self) -> CellKind {
        CellKind::Occupancy
    }

    fn channels(&self) -> usize {
        2
    }

    fn check(&self, _scan: &PreparedScan, _compat: Compat) -> Result<()> {
        Ok(())
    }

    fn update(&self, ctx: &UpdateContext, folds: &mut Folds) -> Result<()> {
        fold(ctx, folds);
        Ok(())
    }

    fn posterior<'s>(&self, stats: &'s [f32]) -> Posterior<'s> {
        Posterior::Beta { a: self.params.prior_a + stats[0], b: self.params.prior_b + stats[1] }
    }

    fn value(&self, stats: Option<&[f32]>) -> CellValue {
        match stats {
            None => CellValue::unknown(),
            // la3dm: cells of an allocated block keep the prior and are judged by it, as in LA3DM.
            Some(e) => occupancy_value(e, &self.params, self.compat == Compat::La3dm || e[0] + e[1] > 0.0),
        }
    }

    fn params(&self) -> serde_json::Value {
        serde_json::to_value(&self.params).expect("params serialise")
    }
}
