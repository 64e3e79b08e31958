//! Closed-form Gaussian posterior and interval probabilities.

use crate::params::GaussianParams;

/// Posterior mean and variance from `[Σ k, Σ k·f]`.
pub fn gaussian_mean_variance(stats: &[f32], p: &GaussianParams) -> (f32, f32) {
    let w = p.lambda + stats[0];
    ((p.lambda * p.mu0 + stats[1]) / w, p.sigma2 / w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn posterior_follows_the_closed_form() {
        let p = GaussianParams { field: "f".into(), mu0: 0.2, lambda: 2.0, sigma2: 0.04 };
        let (m, v) = gaussian_mean_variance(&[0.0, 0.0], &p);
        assert!((m - 0.2).abs() < 1e-7 && (v - 0.02).abs() < 1e-7);
        // Three unit-weight measurements 0.8: (2·0.2 + 2.4)/5.
        let (m, v) = gaussian_mean_variance(&[3.0, 2.4], &p);
        assert!((m - 0.56).abs() < 1e-6 && (v - 0.008).abs() < 1e-7);
    }
}
