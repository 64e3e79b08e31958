//! mlmap: multilayer Bayesian kernel inference mapping.
//!
//! The facade over the workspace: the map core ([`core`]), the layer plugins
//! ([`semantic`], [`occupancy`]), the dataset readers ([`datasets`]), the camera
//! front end ([`frontend`]: ONNX segmentation, `mlmap segment`, `model:` datasets), and the
//! configuration, evaluation and benchmark code the `mlmap` command uses.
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
pub mod bench;
pub mod config;
pub mod dataset;
pub mod demo;
pub mod eval;
pub mod export;
pub mod import;
pub mod label;
pub mod layers;
pub mod octomap_baseline;
pub mod progress;
pub mod render;
pub mod segment;
pub mod segmented;
pub mod setup;
pub mod summary;

pub use mlmap_core as core;
pub use mlmap_datasets as datasets;
pub use mlmap_frontend as frontend;
pub use mlmap_gaussian as gaussian;
pub use mlmap_occupancy as occupancy;
pub use mlmap_semantic as semantic;
pub use mlmap_traversability as traversability;
