//! The workspace's one random-number source, SplitMix64. Maps and the
//! synthetic world draw counter-based numbers: a draw depends only on (seed,
//! stream, counter), never on thread scheduling, so results are reproducible.
//! Tests that want a stream of numbers use [`SeededRng`].

/// SplitMix64 finaliser: a bijective 64-bit mix with good avalanche.
#[inline]
pub fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Stable 64-bit id of a name (FNV-1a), for per-layer streams.
pub fn stream_id(name: &str) -> u64 {
    name.bytes().fold(0xCBF2_9CE4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01B3))
}

/// A hash as a uniform number in `[0, 1)`, from its 53 high bits.
#[inline]
pub fn unit(h: u64) -> f64 {
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A uniform draw in `[0, 1)` for `(seed, stream, scan, index)`.
#[inline]
pub fn uniform(seed: u64, stream: u64, scan: u64, index: u64) -> f64 {
    unit(mix(mix(mix(seed ^ 0x9E37_79B9_7F4A_7C15) ^ stream) ^ scan.wrapping_mul(0xD6E8_FEB8_6659_FD93) ^ mix(index)))
}

/// A sequential SplitMix64 generator, for tests and one-off draws.
#[derive(Clone, Debug)]
pub struct SeededRng(u64);

impl SeededRng {
    pub fn new(seed: u64) -> Self {
        SeededRng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix(self.0)
    }

    /// Uniform in `(0, 1]` (never 0, so its logarithm is finite).
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_reproducible_and_roughly_uniform() {
        assert_eq!(uniform(1, 2, 3, 4), uniform(1, 2, 3, 4));
        assert_ne!(uniform(1, 2, 3, 4), uniform(1, 2, 3, 5));
        assert_ne!(uniform(1, 2, 3, 4), uniform(2, 2, 3, 4));
        let n = 100_000;
        let mean: f64 = (0..n).map(|i| uniform(7, 0, 0, i)).sum::<f64>() / n as f64;
        assert!((mean - 0.5).abs() < 0.005, "mean {mean}");
        let below: usize = (0..n).filter(|&i| uniform(7, 1, 2, i) < 0.25).count();
        assert!((below as f64 / n as f64 - 0.25).abs() < 0.005);
    }
}
