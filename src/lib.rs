//! mlmap: multilayer Bayesian kernel inference mapping.
//!
//! The library an application embeds: configuration with the original
//! parameter names ([`config`]), the layer registry ([`layers`]), map set-up,
//! loading and saving ([`setup`]) and dataset opening ([`dataset`]), over the
//! map core ([`core`]), the layer plugins ([`semantic`], [`occupancy`],
//! [`traversability`], [`gaussian`]), the readers ([`datasets`]) and the
//! synthetic world ([`sim`]). It has no
//! command line, no liboctomap and, unless the `frontend` feature is on, no
//! onnxruntime; exports live in `mlmap-io`, the command in `mlmap-cli`.
//!
//! ```no_run
//! use std::path::Path;
//! let cfg = mlmap::config::load(
//!     Some(Path::new("config/methods/semantic_bki.yaml")),
//!     Some(Path::new("config/datasets/sim_unstructured_annotated.yaml")),
//!     &[],
//! ).unwrap();
//! let mut map = mlmap::setup::new_map(&cfg).unwrap();
//! let scans = mlmap::dataset::open(&cfg).unwrap();
//! for i in 0..scans.len() {
//!     map.insert(&scans.scan(i).unwrap()).unwrap();
//! }
//! println!("{:?}", map.value_at([1.45, 1.45, 0.25]).unwrap());
//! ```
pub mod allocator;
pub mod config;
pub mod dataset;
pub mod error;
pub mod layers;
pub mod original;
#[cfg(feature = "frontend")]
pub mod segmented;
pub mod setup;

pub use error::{Error, Result};
pub use mlmap_core as core;
pub use mlmap_datasets as datasets;
#[cfg(feature = "frontend")]
pub use mlmap_frontend as frontend;
pub use mlmap_gaussian as gaussian;
pub use mlmap_occupancy as occupancy;
pub use mlmap_semantic as semantic;
pub use mlmap_sim as sim;
pub use mlmap_traversability as traversability;
