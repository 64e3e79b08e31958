//! From Beta evidence to occupancy probability, variance and state.

use mlmap_core::{CellState, CellValue};

use crate::params::OccupancyParams;

/// Mean and variance of Beta(a, b).
pub fn beta_mean_variance(a: f32, b: f32) -> (f32, f32) {
    let s = a + b;
    (a / s, a * b / (s * s * (s + 1.0)))
}

/// A cell's value from its evidence `[Σ k·y, Σ k·(1 − y)]`.
pub fn occupancy_value(evidence: &[f32], params: &OccupancyParams, known: bool) -> CellValue {
    if !known {
        return CellValue::unknown();
    }
    let (p, var) = beta_mean_variance(params.prior_a + evidence[0], params.prior_b + evidence[1]);
    let state = if var > params.var_thresh {
        CellState::Unknown
    } else if p > params.occupied_thresh {
        CellState::Occupied
    } else if p < params.free_thresh {
        CellState::Free
    } else {
        CellState::Unknown
    };
    CellValue { state, class: None, probabilities: None, p: Some(p), variance: Some(var) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thresholds_decide_the_state() {
        let params = OccupancyParams { var_thresh: 100.0, prior_a: 0.001, prior_b: 0.001, ..Default::default() };
        assert_eq!(occupancy_value(&[2.0, 0.1], &params, true).state, CellState::Occupied);
        assert_eq!(occupancy_value(&[0.1, 2.0], &params, true).state, CellState::Free);
        assert_eq!(occupancy_value(&[1.0, 1.0], &params, true).state, CellState::Unknown);
        let strict = OccupancyParams { var_thresh: 0.01, ..params };
        assert_eq!(occupancy_value(&[2.0, 0.1], &strict, true).state, CellState::Unknown);
        let (m, v) = beta_mean_variance(2.0, 3.0);
        assert!((m - 0.4).abs() < 1e-7 && (v - 0.04).abs() < 1e-7);
    }
}
