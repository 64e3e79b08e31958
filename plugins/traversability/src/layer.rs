//! The traversability layer as a map plugin.

use mlmap_core::{
    CellKind, CellState, CellValue, Compat, Folds, Layer, MapError, Posterior, PreparedScan, Result, UpdateContext,
    TRAVERSABILITY,
};

use crate::params::{Coupling, Source, TraversabilityParams};
use crate::update::fold;

/// Beta traversability layer.
pub struct TraversabilityLayer {
    name: String,
    params: TraversabilityParams,
    compat: Compat,
}

impl TraversabilityLayer {
    pub fn new(name: &str, params: TraversabilityParams, compat: Compat) -> Result<Self> {
        params.validate().map_err(|r| MapError::layer(name, r))?;
        let confidence = params.sources.iter().any(|s| matches!(s.coupling(), Coupling::Confidence { .. }));
        if confidence && compat == Compat::La3dm {
            // The original's sequence binarises pseudo-labels by majority per voxel: no weights.
            return Err(MapError::layer(name, "coupling `confidence` needs `compat: exact`"));
        }
        Ok(TraversabilityLayer { name: name.to_string(), params, compat })
    }

    fn known(&self, stats: &[f32]) -> bool {
        self.compat == Compat::La3dm || stats[0] + stats[1] > 0.0
    }
}

impl Layer for TraversabilityLayer {
    fn name(&self) -> &str {
        &self.name
    }

    fn kind(&self) -> &'static str {
        "traversability"
    }

    fn reads(&self) -> Vec<String> {
        self.params.reads()
    }

    fn cell_kind(&self) -> CellKind {
        CellKind::Probability { of: "traversable".into() }
    }

    fn channels(&self) -> usize {
        2
    }

    fn skips(&self, scan: &PreparedScan, fresh: &[bool]) -> Option<String> {
        let network = self.params.sources.iter().any(|s| matches!(s, Source::Network));
        if network && scan.hits.fields.contains_key(TRAVERSABILITY) || fresh.iter().any(|&f| f) {
            return None;
        }
        let reads = self.params.reads();
        Some(match (network, reads.is_empty()) {
            (true, true) => format!("the scan has no `{TRAVERSABILITY}` field"),
            (true, false) => format!("the scan has no `{TRAVERSABILITY}` field and layers {reads:?} did not take it"),
            (false, _) => format!("layers {reads:?} did not take the scan"),
        })
    }

    fn check(&self, scan: &PreparedScan, _compat: Compat) -> Result<()> {
        let wants_network = self.params.sources.iter().any(|s| matches!(s, Source::Network));
        if let (true, Some(t)) = (wants_network, scan.hits.fields.get(TRAVERSABILITY)) {
            if let Some(v) = t.iter().find(|v| v.is_finite() && !(0.0..=1.0).contains(*v)) {
                return Err(MapError::BadScan {
                    scan: scan.sequence,
                    reason: format!("traversability {v} is outside [0, 1] (layer `{}`)", self.name),
                });
            }
        }
        Ok(())
    }

    fn update(&self, ctx: &UpdateContext, folds: &mut Folds) -> Result<()> {
        fold(ctx, folds, &self.name, &self.params.sources)
    }

    fn posterior<'s>(&self, stats: &'s [f32]) -> Posterior<'s> {
        Posterior::Beta { a: self.params.prior_a + stats[0], b: self.params.prior_b + stats[1] }
    }

    fn value(&self, stats: Option<&[f32]>) -> CellValue {
        match stats {
            Some(s) if self.known(s) => {
                let (a, b) = (self.params.prior_a + s[0], self.params.prior_b + s[1]);
                let t = a + b;
                CellValue {
                    state: CellState::Observed,
                    class: None,
                    probabilities: None,
                    p: Some(a / t),
                    variance: Some(a * b / (t * t * (t + 1.0))),
                }
            }
            _ => CellValue::unknown(),
        }
    }

    fn state(&self, stats: Option<&[f32]>) -> CellState {
        match stats {
            Some(s) if self.known(s) => CellState::Observed,
            _ => CellState::Unknown,
        }
    }

    fn params(&self) -> serde_json::Value {
        serde_json::to_value(&self.params).expect("params serialise")
    }
}
