//! Shared helpers of the integration tests.
#![allow(dead_code)]

use mlmap_labeling::{GridGeometry, GridLayer};

/// SplitMix64: a tiny seeded generator, so tests need no extra dependency.
pub struct SeededRng(u64);

impl SeededRng {
    pub fn new(seed: u64) -> Self {
        SeededRng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1].
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// A square grid of `n × n` cells of size `res` with its corner at the origin.
pub fn square_grid(n: usize, res: f64) -> GridGeometry {
    GridGeometry::new([0.0, 0.0], res, [n, n]).unwrap()
}

/// A layer of heights `f(x, y)` at the cell centres.
pub fn heights(geometry: GridGeometry, f: impl Fn(f64, f64) -> f64) -> GridLayer {
    GridLayer::from_fn(geometry, |x, y| f(x, y) as f32)
}
