//! The inference mode: exact BKI or the original's numbers with their quirks.

use serde::{Deserialize, Serialize};

/// `compat` parameter.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Compat {
    /// Every training point within `ell` of a cell centre contributes exactly
    /// once; cells without evidence stay UNKNOWN.
    #[default]
    Exact,
    /// Reproduces LA3DM / MultiLayerMapping: kernel support limited to a cell's
    /// block and its 6 face neighbours, points on block faces counted in both
    /// blocks, every cell of a touched block updated, the sensor origin added
    /// once per beam as a free sample, traversability input without free
    /// samples or range limit.
    La3dm,
}

impl std::str::FromStr for Compat {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "exact" => Ok(Compat::Exact),
            "la3dm" => Ok(Compat::La3dm),
            other => Err(format!("expected `exact` or `la3dm`, got `{other}`")),
        }
    }
}
