//! Pseudo-measurements from other layers' posteriors.

use mlmap_core::rng::uniform;

/// Beta(a, b) from a Dirichlet: summed concentrations of the traversable and
/// untraversable classes (others, class 0 included, count for neither).
pub fn semantic_beta(evidence: &[f32], prior: f32, traversable: &[u32], untraversable: &[u32]) -> (f32, f32) {
    let sum = |set: &[u32]| set.iter().filter_map(|&c| evidence.get(c as usize)).map(|e| e + prior).sum::<f32>();
    (sum(traversable), sum(untraversable))
}

/// The mode of Beta(a, b), with the original's edge cases: 0 if a ≤ 1 < b,
/// 1 if b ≤ 1 < a, 0.5 if both ≤ 1.
pub fn beta_mode(a: f32, b: f32) -> f32 {
    match (a > 1.0, b > 1.0) {
        (true, true) => (a - 1.0) / (a + b - 2.0),
        (false, true) => 0.0,
        (true, false) => 1.0,
        (false, false) => 0.5,
    }
}

/// A measurement with probability `p` of being traversable: a seeded draw, or `p` itself.
pub fn measurement(p: f32, sample: bool, seed: u64, stream: u64, scan: u64, index: u64) -> f32 {
    if sample {
        if uniform(seed, stream, scan, index) <= p as f64 {
            1.0
        } else {
            0.0
        }
    } else {
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mode_edge_cases_follow_the_original() {
        assert!((beta_mode(3.0, 2.0) - 2.0 / 3.0).abs() < 1e-7);
        assert_eq!(beta_mode(0.5, 4.0), 0.0);
        assert_eq!(beta_mode(4.0, 1.0), 1.0);
        assert_eq!(beta_mode(0.2, 0.3), 0.5);
    }

    #[test]
    fn dirichlet_reduces_to_class_set_sums() {
        let (a, b) = semantic_beta(&[5.0, 1.0, 2.0, 3.0], 0.5, &[1], &[2, 3]);
        assert_eq!((a, b), (1.5, 6.0));
        // Ids beyond the layer's classes are ignored rather than read out of bounds.
        assert_eq!(semantic_beta(&[1.0, 1.0], 0.0, &[1, 13], &[]).0, 1.0);
    }

    #[test]
    fn sampling_matches_the_probability_on_average() {
        let n = 20_000;
        let ones: f32 = (0..n).map(|i| measurement(0.3, true, 1, 2, 3, i)).sum();
        assert!((ones / n as f32 - 0.3).abs() < 0.01);
        assert_eq!(measurement(0.3, false, 1, 2, 3, 4), 0.3);
    }
}
