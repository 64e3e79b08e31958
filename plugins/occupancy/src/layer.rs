//! The occupancy layer as a map plugin.

use mlmap_core::{
    carries_evidence, CellKind, CellValue, Compat, Folds, Layer, MapError, Posterior, PreparedScan, Result,
    UpdateContext,
};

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
            // exact: evidence too small to move the prior (core::carries_evidence) is none.
            Some(e) => {
                let known =
                    carries_evidence(&e[..1], self.params.prior_a) || carries_evidence(&e[1..], self.params.prior_b);
                occupancy_value(e, &self.params, self.compat == Compat::La3dm || known)
            }
        }
    }

    fn params(&self) -> serde_json::Value {
        serde_json::to_value(&self.params).expect("params serialise")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mlmap_core::CellState;

    #[test]
    fn evidence_that_cannot_move_the_prior_is_unknown_in_exact_mode() {
        // Beta(1, 3): p = 0.25 reads FREE wherever the cell counts as observed.
        let params = OccupancyParams { prior_a: 1.0, prior_b: 3.0, ..Default::default() };
        let exact = OccupancyLayer::new("occupancy", params.clone(), Compat::Exact).unwrap();
        let la3dm = OccupancyLayer::new("occupancy", params, Compat::La3dm).unwrap();
        let faint = [0.0f32, 1e-9]; // 3 + 1e-9 == 3 in f32
        assert_eq!(exact.value(Some(&faint)).state, CellState::Unknown);
        assert_eq!(la3dm.value(Some(&faint)).state, CellState::Free);
        assert_eq!(exact.value(Some(&[0.0, 0.5])).state, CellState::Free);
    }
}
