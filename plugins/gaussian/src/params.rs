//! Parameters of a Gaussian layer.

use serde::{Deserialize, Serialize};

/// `field`: the scan field with the measurements; `mu0`: prior mean;
/// `lambda`: confidence in the prior (pseudo-count); `sigma2`: measurement noise variance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaussianParams {
    pub field: String,
    pub mu0: f32,
    pub lambda: f32,
    pub sigma2: f32,
}

impl GaussianParams {
    pub fn validate(&self) -> Result<(), String> {
        if self.field.is_empty() {
            return Err("field must name a scan field".into());
        }
        if !self.mu0.is_finite() {
            return Err(format!("mu0 must be finite, got {}", self.mu0));
        }
        if !(self.lambda.is_finite() && self.lambda > 0.0) {
            return Err(format!("lambda must be positive, got {}", self.lambda));
        }
        if !(self.sigma2.is_finite() && self.sigma2 > 0.0) {
            return Err(format!("sigma2 must be positive, got {}", self.sigma2));
        }
        Ok(())
    }
}
