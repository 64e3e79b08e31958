//! The semantic layer as a map plugin.

use mlmap_core::{
    carries_evidence, categorical_argmax, CellKind, CellState, CellValue, Compat, Folds, Layer, MapError, Posterior,
    PreparedScan, Result, UpdateContext,
};

use crate::params::SemanticParams;
use crate::posterior::dirichlet_value;
use crate::update::fold;

/// Dirichlet layer over `num_class` classes.
pub struct SemanticLayer {
    name: String,
    params: SemanticParams,
    compat: Compat,
}

impl SemanticLayer {
    pub fn new(name: &str, params: SemanticParams, compat: Compat) -> Result<Self> {
        params.validate().map_err(|r| MapError::layer(name, r))?;
        Ok(SemanticLayer { name: name.to_string(), params, compat })
    }

    pub fn params_typed(&self) -> &SemanticParams {
        &self.params
    }
}

impl Layer for SemanticLayer {
    fn name(&self) -> &str {
        &self.name
    }

    fn kind(&self) -> &'static str {
        "semantic"
    }

    fn cell_kind(&self) -> CellKind {
        CellKind::Categorical { classes: self.params.num_class }
    }

    fn channels(&self) -> usize {
        self.params.num_class
    }

    fn skips(&self, scan: &PreparedScan, _fresh: &[bool]) -> Option<String> {
        scan.hits.labels.is_none().then(|| "the scan has no per-point labels".to_string())
    }

    fn check(&self, scan: &PreparedScan, compat: Compat) -> Result<()> {
        let Some(labels) = &scan.hits.labels else {
            return Ok(());
        };
        if compat == Compat::Exact {
            if let Some((i, l)) = labels.iter().enumerate().find(|(_, &l)| l as usize >= self.params.num_class) {
                return Err(MapError::BadScan {
                    scan: scan.sequence,
                    reason: format!(
                        "label {l} at voxel {i} is not below num_class {} (layer `{}`)",
                        self.params.num_class, self.name
                    ),
                });
            }
        }
        Ok(())
    }

    fn update(&self, ctx: &UpdateContext, folds: &mut Folds) -> Result<()> {
        fold(ctx, folds, self.params.num_class);
        Ok(())
    }

    fn posterior<'s>(&self, stats: &'s [f32]) -> Posterior<'s> {
        Posterior::Categorical { evidence: stats, prior: self.params.prior }
    }

    fn value(&self, stats: Option<&[f32]>) -> CellValue {
        match stats {
            None => CellValue::unknown(),
            // la3dm: the original updates every cell of a touched block, so all are known.
            Some(e) => dirichlet_value(
                e,
                self.params.prior,
                self.compat == Compat::La3dm || carries_evidence(e, self.params.prior),
            ),
        }
    }

    fn state(&self, stats: Option<&[f32]>) -> CellState {
        let Some(e) = stats else { return CellState::Unknown };
        if self.compat == Compat::Exact && !carries_evidence(e, self.params.prior) {
            return CellState::Unknown;
        }
        let best = categorical_argmax(e, self.params.prior);
        if best == 0 {
            CellState::Free
        } else {
            CellState::Occupied
        }
    }

    fn params(&self) -> serde_json::Value {
        serde_json::to_value(&self.params).expect("params serialise")
    }

    fn class_names(&self) -> Vec<String> {
        self.params.class_names.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layer(compat: Compat) -> SemanticLayer {
        let params = SemanticParams { num_class: 3, prior: 0.001, class_names: Vec::new() };
        SemanticLayer::new("semantic", params, compat).unwrap()
    }

    #[test]
    fn evidence_that_cannot_move_the_prior_is_unknown_in_exact_mode() {
        let (exact, la3dm) = (layer(Compat::Exact), layer(Compat::La3dm));
        let faint = [1e-12f32, 0.0, 0.0]; // 0.001 + 1e-12 == 0.001 in f32: a uniform posterior
        assert_eq!(exact.value(Some(&faint)).state, CellState::Unknown);
        assert_eq!(exact.state(Some(&faint)), CellState::Unknown);
        assert_eq!(la3dm.state(Some(&faint)), CellState::Free, "la3dm keeps the original's tie to class 0");
        let seen = [0.0f32, 1e-6, 0.0];
        assert_eq!(exact.value(Some(&seen)).state, CellState::Occupied);
        assert_eq!(exact.state(Some(&seen)), CellState::Occupied);
    }
}
