//! Parameters of the occupancy layer, by the original names.

use serde::{Deserialize, Serialize};

/// LA3DM BGKOctoMap parameters (defaults as the original code).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OccupancyParams {
    pub free_thresh: f32,
    pub occupied_thresh: f32,
    pub var_thresh: f32,
    pub prior_a: f32,
    pub prior_b: f32,
}

impl Default for OccupancyParams {
    fn default() -> Self {
        OccupancyParams { free_thresh: 0.3, occupied_thresh: 0.7, var_thresh: 1.0, prior_a: 1.0, prior_b: 1.0 }
    }
}

impl OccupancyParams {
    pub fn validate(&self) -> Result<(), String> {
        if !(0.0..=1.0).contains(&self.free_thresh) || !(0.0..=1.0).contains(&self.occupied_thresh) {
            return Err("free_thresh and occupied_thresh must lie in [0, 1]".into());
        }
        if self.free_thresh > self.occupied_thresh {
            return Err(format!("free_thresh {} exceeds occupied_thresh {}", self.free_thresh, self.occupied_thresh));
        }
        if !(self.var_thresh >= 0.0) {
            return Err(format!("var_thresh must be non-negative, got {}", self.var_thresh));
        }
        if !(self.prior_a > 0.0 && self.prior_b > 0.0) {
            return Err("prior_A and prior_B must be positive".into());
        }
        Ok(())
    }
}
