//! Shared helpers of the integration tests.
#![allow(dead_code)]

use mlmap_labeling::{GridGeometry, GridLayer};

#[allow(unused_imports)]
pub use mlmap_core::rng::SeededRng;

/// A square grid of `n × n` cells of size `res` with its corner at the origin.
pub fn square_grid(n: usize, res: f64) -> GridGeometry {
    GridGeometry::new([0.0, 0.0], res, [n, n]).unwrap()
}

/// A layer of heights `f(x, y)` at the cell centres.
pub fn heights(geometry: GridGeometry, f: impl Fn(f64, f64) -> f64) -> GridLayer {
    GridLayer::from_fn(geometry, |x, y| f(x, y) as f32)
}
