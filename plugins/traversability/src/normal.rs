//! The normal distribution, for layers that threshold a Gaussian posterior.

/// Standard normal CDF (Abramowitz–Stegun 7.1.26 erf, |error| < 1.5e-7).
pub fn normal_cdf(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * z);
    let poly =
        t * (0.254_829_592 + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-z * z).exp();
    if x >= 0.0 {
        0.5 * (1.0 + erf)
    } else {
        0.5 * (1.0 - erf)
    }
}

/// `P(low ≤ μ ≤ high)` for `μ ~ N(mean, variance)`.
pub fn probability_in_interval(mean: f32, variance: f32, low: f32, high: f32) -> f32 {
    let s = (variance as f64).sqrt();
    if !(s > 0.0) {
        return if (low..=high).contains(&mean) { 1.0 } else { 0.0 };
    }
    let a = normal_cdf((low as f64 - mean as f64) / s);
    let b = normal_cdf((high as f64 - mean as f64) / s);
    (b - a).clamp(0.0, 1.0) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_probabilities() {
        assert!((probability_in_interval(0.0, 1.0, -1.96, 1.96) - 0.95).abs() < 1e-3);
        assert!((probability_in_interval(0.5, 1e-6, 0.4, 0.6) - 1.0).abs() < 1e-6);
        assert!(probability_in_interval(0.0, 1e-6, 0.4, 0.6) < 1e-6);
        assert!((probability_in_interval(1.0, 0.25, 1.0, 10.0) - 0.5).abs() < 1e-4);
        assert_eq!(probability_in_interval(0.5, 0.0, 0.4, 0.6), 1.0);
    }
}
