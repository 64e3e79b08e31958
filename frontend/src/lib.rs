//! Camera front end of mlmap: runs the multitask segmentation network exported
//! by `training/` (`mlmap_training.export`: input `image`, outputs
//! `semantic_logits` and `traversability_logits`) through onnxruntime and turns
//! a segmented RGB-D frame into a labelled [`mlmap_core::Scan`] for the map.
//!
//! The `mlmap` command uses it for `mlmap segment`, for camera datasets with a
//! `model:` (`src/segmented.rs`) and for `mlmap demo --model`.
//!
//! onnxruntime is loaded at run time ([`runtime`]): from `ORT_DYLIB_PATH`, or
//! from the project's `.venv` (the PyPI wheel installed by `scripts/setup.sh`),
//! found from the current directory upwards. A missing library or model is an
//! error, not a panic.
//!
//! ```no_run
//! use std::path::Path;
//! use mlmap_frontend::{backproject, Intrinsics, Segmenter};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let (width, height) = (64, 48);
//! let rgb = vec![128u8; width * height * 3];
//! let depth = vec![5.0f32; width * height];
//! let mut segmenter = Segmenter::load(Path::new("models/mtl_tiny.onnx"), 1)?;
//! let segmentation = segmenter.segment(&rgb, width, height)?;
//! let intrinsics = Intrinsics { fx: 50.0, fy: 50.0, cx: 32.0, cy: 24.0 };
//! let scan = backproject(&segmentation, &depth, intrinsics, mlmap_core::Transform::default(), 2)?;
//! assert_eq!(scan.labels.as_ref().unwrap().len(), scan.len());
//! # Ok(())
//! # }
//! ```

pub mod backproject;
pub mod runtime;
pub mod segmenter;

pub use backproject::{backproject, BackprojectError, Intrinsics};
pub use runtime::RuntimeError;
pub use segmenter::{Segmentation, Segmenter, SegmenterError};
