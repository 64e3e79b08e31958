//! The traversability layer: a Beta posterior per cell whose evidence comes
//! from configured sources (the paper's semantic-traversability mapping).
//!
//! - `network`: the per-point traversability measurement of the scan (0/1 or
//!   a probability, a soft measurement);
//! - `semantic`: Algorithm 1 — the Dirichlet of the point's cell in a semantic
//!   layer is reduced to Beta(Σ traversable α, Σ untraversable α); its mode is
//!   the probability of a Bernoulli pseudo-measurement, drawn from a seeded
//!   counter-based RNG (`coupling: sample`), used as a soft measurement
//!   (`coupling: expected`), or as one weighted by the posterior's certainty
//!   (`coupling: confidence`, [`Coupling::Confidence`]);
//! - `gaussian`: the probability that a Gaussian layer's field lies in
//!   `[low, high]`, sampled or expected the same way.
//!
//! Every source adds one measurement per training point (a confidence-coupled
//! one `w ∈ [0, 1]` of one): `α += k·Σ w·y`, `β += k·Σ w·(1 − y)`.
//!
//! ```
//! use mlmap_core::{Compat, Layer};
//! use mlmap_traversability::{Source, TraversabilityLayer, TraversabilityParams};
//! let p = TraversabilityParams { prior_a: 0.001, prior_b: 0.001, sources: vec![Source::Network] };
//! let layer = TraversabilityLayer::new("traversability", p, Compat::Exact).unwrap();
//! assert!(layer.value(Some(&[3.0, 1.0])).p.unwrap() > 0.7);
//! ```
// `!(x > 0.0)`-style checks are deliberate: they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
mod layer;
pub mod normal;
mod params;
mod pseudo;
mod update;

pub use layer::TraversabilityLayer;
pub use params::{Coupling, Source, TraversabilityParams};
pub use pseudo::{beta_mode, semantic_beta};
