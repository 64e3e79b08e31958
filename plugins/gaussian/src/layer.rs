//! The Gaussian layer as a map plugin.

use mlmap_core::{
    CellKind, CellState, CellValue, Compat, Folds, Layer, MapError, Posterior, PreparedScan, Result, UpdateContext,
};

use crate::params::GaussianParams;
use crate::posterior::gaussian_mean_variance;
use crate::update::fold;

/// A named scalar field.
pub struct GaussianLayer {
    name: String,
    params: GaussianParams,
    compat: Compat,
}

impl GaussianLayer {
    pub fn new(name: &str, params: GaussianParams, compat: Compat) -> Result<Self> {
        params.validate().map_err(|r| MapError::layer(name, r))?;
        Ok(GaussianLayer { name: name.to_string(), params, compat })
    }
}

impl Layer for GaussianLayer {
    fn name(&self) -> &str {
        &self.name
    }

    fn kind(&self) -> &'static str {
        "gaussian"
    }

    fn cell_kind(&self) -> CellKind {
        CellKind::ScalarField { field: self.params.field.clone() }
    }

    fn channels(&self) -> usize {
        2
    }

    fn skips(&self, scan: &PreparedScan, _fresh: &[bool]) -> Option<String> {
        let field = &self.params.field;
        (!scan.hits.fields.contains_key(field)).then(|| format!("the scan has no `{field}` field"))
    }

    fn check(&self, scan: &PreparedScan, _compat: Compat) -> Result<()> {
        if let Some(v) = scan.hits.fields.get(&self.params.field) {
            if v.iter().any(|x| x.is_infinite()) {
                return Err(MapError::BadScan {
                    scan: scan.sequence,
                    reason: format!("field `{}` has infinite values (layer `{}`)", self.params.field, self.name),
                });
            }
        }
        Ok(())
    }

    fn update(&self, ctx: &UpdateContext, folds: &mut Folds) -> Result<()> {
        fold(ctx, folds, &self.params.field);
        Ok(())
    }

    fn posterior<'s>(&self, stats: &'s [f32]) -> Posterior<'s> {
        let (mean, variance) = gaussian_mean_variance(stats, &self.params);
        Posterior::Gaussian { mean, variance }
    }

    fn value(&self, stats: Option<&[f32]>) -> CellValue {
        match stats {
            Some(s) if self.compat == Compat::La3dm || s[0] > 0.0 => {
                let (mean, variance) = gaussian_mean_variance(s, &self.params);
                CellValue {
                    state: CellState::Observed,
                    class: None,
                    probabilities: None,
                    p: Some(mean),
                    variance: Some(variance),
                }
            }
            _ => CellValue::unknown(),
        }
    }

    fn params(&self) -> serde_json::Value {
        serde_json::to_value(&self.params).expect("params serialise")
    }
}
