//! Parameters of the traversability layer and its evidence sources.

use serde::{Deserialize, Serialize};

/// How a posterior-derived probability becomes a measurement.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Coupling {
    /// A Bernoulli draw from a seeded RNG (the paper).
    #[default]
    Sample,
    /// The probability itself, as a soft measurement (no sampling noise).
    Expected,
    /// The probability as a soft measurement that counts `w` times, `w` the
    /// source's certainty `m` above `floor`: `w = clamp((m − floor) / (1 − floor), 0, 1)`.
    /// For a semantic source `m` is the Dirichlet mass of the winning group
    /// (traversable or untraversable classes) over all classes; for a
    /// Gaussian one `max(p, 1 − p)`. A semantic posterior split between
    /// groups, as a weak segmentation head leaves it, adds little. `exact` only.
    Confidence { floor: f32 },
}

impl Coupling {
    /// How many measurements one of certainty `m` counts for.
    pub fn weight(self, m: f32) -> f32 {
        match self {
            Coupling::Confidence { floor } => ((m - floor) / (1.0 - floor)).clamp(0.0, 1.0),
            Coupling::Sample | Coupling::Expected => 1.0,
        }
    }
}

/// One source of traversability evidence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "source", rename_all = "lowercase")]
pub enum Source {
    /// The scan's per-point traversability channel.
    Network,
    /// The posterior of a semantic layer, reduced with class sets.
    Semantic { layer: String, traversable: Vec<u32>, untraversable: Vec<u32>, coupling: Coupling },
    /// The probability that a Gaussian layer's mean lies in `[low, high]`.
    Gaussian { layer: String, low: f32, high: f32, coupling: Coupling },
}

impl Source {
    /// How the source's probability becomes a measurement (the network's is used as it is).
    pub fn coupling(&self) -> Coupling {
        match self {
            Source::Semantic { coupling, .. } | Source::Gaussian { coupling, .. } => *coupling,
            Source::Network => Coupling::Expected,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TraversabilityParams {
    pub prior_a: f32,
    pub prior_b: f32,
    pub sources: Vec<Source>,
}

impl TraversabilityParams {
    pub fn validate(&self) -> Result<(), String> {
        if !(self.prior_a > 0.0 && self.prior_b > 0.0) {
            return Err("prior_A and prior_B must be positive".into());
        }
        if self.sources.is_empty() {
            return Err("needs at least one evidence source (network, semantic, gaussian)".into());
        }
        for s in &self.sources {
            match s {
                Source::Semantic { traversable, untraversable, .. } => {
                    if traversable.is_empty() && untraversable.is_empty() {
                        return Err("a semantic source needs traversable or untraversable classes".into());
                    }
                    if let Some(c) = traversable.iter().find(|c| untraversable.contains(c)) {
                        return Err(format!("class {c} is both traversable and untraversable"));
                    }
                }
                Source::Gaussian { low, high, .. } if !(low <= high) => {
                    return Err(format!("gaussian source interval [{low}, {high}] is empty"));
                }
                _ => {}
            }
            if let Coupling::Confidence { floor } = s.coupling() {
                if !(0.0..1.0).contains(&floor) {
                    return Err(format!("certainty_floor {floor} must be in [0, 1)"));
                }
            }
        }
        Ok(())
    }

    /// Layers the sources read.
    pub fn reads(&self) -> Vec<String> {
        self.sources
            .iter()
            .filter_map(|s| match s {
                Source::Semantic { layer, .. } | Source::Gaussian { layer, .. } => Some(layer.clone()),
                Source::Network => None,
            })
            .collect()
    }
}
