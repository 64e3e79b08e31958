//! Slope: the angle between the surface normal and the vertical.
//!
//! `θ = acos(n_z)`; score `s = 1 − θ/θ_crit` if `θ < θ_crit`, else 0.

use serde::Deserialize;

use crate::error::{require_positive, Result};
use crate::filters::critical_score;
use crate::filters::normals::NormalField;
use crate::grid::GridLayer;

/// Parameters of the slope filter (YAML section `slope`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlopeParams {
    /// θ_crit: the steepest slope the robot can climb (rad).
    pub critical_value: f64,
}

impl SlopeParams {
    pub fn validate(&self) -> Result<()> {
        require_positive("slope.critical_value", self.critical_value)
    }
}

/// Slope angle `acos(n_z)` per cell (rad); `NaN` where the normal is unknown.
///
/// Evaluated as `atan2(|n_xy|, n_z)`, equal for a unit normal but accurate
/// near flat ground, where `acos` of an `f32` would lose half its digits.
pub fn slope_angle(normals: &NormalField) -> GridLayer {
    let values = normals
        .normals()
        .iter()
        .map(|n| {
            let (x, y, z) = (n[0] as f64, n[1] as f64, n[2] as f64);
            x.hypot(y).atan2(z) as f32
        })
        .collect();
    GridLayer::from_sized(*normals.geometry(), values)
}

/// Slope score per cell from the slope angle.
pub fn slope_score(angle: &GridLayer, params: &SlopeParams) -> GridLayer {
    let values = angle.values().iter().map(|&a| critical_score(a, params.critical_value)).collect();
    GridLayer::from_sized(*angle.geometry(), values)
}
