//! The occupancy layer: LA3DM's BGKOctoMap, a Beta posterior per cell.
//!
//! Hits count as occupied (y = 1), free-space samples as free (y = 0); a cell
//! gets `α += Σ k·y`, `β += Σ k·(1 − y)`. Its state follows the original's
//! thresholds: UNKNOWN if the variance exceeds `var_thresh`, OCCUPIED above
//! `occupied_thresh`, FREE below `free_thresh`, UNKNOWN between.
//!
//! ```
//! use mlmap_core::{CellState, Compat, Layer};
//! use mlmap_occupancy::{OccupancyLayer, OccupancyParams};
//! let layer = OccupancyLayer::new("occupancy", OccupancyParams::default(), Compat::Exact).unwrap();
//! assert_eq!(layer.value(Some(&[5.0, 0.0])).state, CellState::Occupied);
//! ```
// `!(x > 0.0)`-style checks are deliberate: they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
mod layer;
mod params;
mod posterior;
mod update;

pub use layer::OccupancyLayer;
pub use params::OccupancyParams;
pub use posterior::{beta_mean_variance, occupancy_value};
