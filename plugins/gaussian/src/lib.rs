//! A Gaussian scalar-field layer: friction, temperature, signal strength, ...
//!
//! Measurements `f_i ~ N(μ, σ²)` with known noise and a conjugate prior
//! `μ ~ N(μ0, σ²/λ)` give, with kernel weights (the paper's friction example):
//! mean `(λμ0 + Σ k_i f_i)/(λ + Σ k_i)`, variance `σ²/(λ + Σ k_i)`.
//! A cell stores the sufficient statistics `Σ k_i` and `Σ k_i f_i`.
//!
//! ```
//! use mlmap_core::{Compat, Layer};
//! use mlmap_gaussian::{GaussianLayer, GaussianParams};
//! let p = GaussianParams { field: "friction".into(), mu0: 0.5, lambda: 1.0, sigma2: 0.01 };
//! let layer = GaussianLayer::new("friction", p, Compat::Exact).unwrap();
//! let v = layer.value(Some(&[3.0, 2.4]));
//! assert!((v.p.unwrap() - (0.5 + 2.4) / 4.0).abs() < 1e-6);
//! ```
mod layer;
mod params;
mod posterior;
mod update;

pub use layer::GaussianLayer;
pub use params::GaussianParams;
pub use posterior::gaussian_mean_variance;
