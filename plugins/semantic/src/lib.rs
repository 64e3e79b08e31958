//! The semantic layer: a Dirichlet posterior over classes per cell (S-BKI).
//!
//! Each training point with class `c` adds `k(d)` to the concentration of
//! class `c` in every cell within the kernel support; free-space samples
//! count as class 0. A cell's class is the argmax; class 0 means FREE.
//!
//! ```
//! use mlmap_core::{Compat, Layer};
//! use mlmap_semantic::{SemanticLayer, SemanticParams};
//! let layer = SemanticLayer::new("semantic", SemanticParams { num_class: 4, prior: 0.001, class_names: vec![] }, Compat::Exact).unwrap();
//! assert_eq!(layer.channels(), 4);
//! let v = layer.value(Some(&[0.0, 2.0, 0.0, 0.0]));
//! assert_eq!(v.class, Some(1));
//! ```
mod layer;
mod params;
mod posterior;
mod update;

pub use layer::SemanticLayer;
pub use params::SemanticParams;
pub use posterior::dirichlet_value;
