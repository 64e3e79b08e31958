//! mlmap-core: the storage, geometry and inference machinery of mlmap.
//!
//! It knows no particular layer: semantic, occupancy, traversability and
//! Gaussian layers live in their own plugin crates and implement [`Layer`].
//! A scan flows `Scan` → [`prepare`] (transform, drop non-finite points,
//! voxel downsample, `max_range`, free samples) → every layer's
//! [`Layer::update`] in dependency order, each folding kernel-weighted
//! evidence into its [`LayerGrid`] with [`integrate`].
//!
//! ```
//! use mlmap_core::{Geometry, SparseKernel};
//! let g = Geometry::new(0.1, 3).unwrap();
//! assert_eq!(g.cells_per_block(), 64);
//! let k = SparseKernel::new(1.0, 1.0).unwrap();
//! assert!((k.value(0.5) - 0.1667).abs() < 1e-4);
//! ```
// `!(x > 0.0)`-style checks are deliberate: they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Lattice loops index several per-axis arrays with one counter.
#![allow(clippy::needless_range_loop)]
pub mod atomic;
pub mod bounded;
pub mod compat;
pub mod error;
pub mod file;
pub mod geometry;
pub mod grid;
pub mod integrate;
pub mod kernel;
pub mod layer;
pub mod map;
pub mod output_dir;
pub mod par;
pub mod prepare;
pub mod radix;
pub mod rng;
pub mod scan;
pub mod spill;
pub mod testing;
pub mod transform;
pub mod voxel;

pub use bounded::KeepReport;
pub use compat::Compat;
pub use error::{MapError, Result};
pub use geometry::{BlockCoord, BlockKey, CellIndex, Geometry};
pub use grid::{BlockStats, CellStats, LayerGrid};
pub use integrate::{
    integrate, Evidence, FoldRequest, FoldTarget, Folds, FreeField, FreeSpaceTerm, IntegrateReport, Plan, PlanCache,
    Support,
};
pub use kernel::{KernelForm, KernelTable, SparseKernel};
pub use layer::{
    carries_evidence, categorical_argmax, CellKind, CellState, CellValue, Layer, LayerView, NearbyReader, Posterior,
    UpdateContext,
};
pub use map::{FoldReport, InsertReport, LayerReport, LayerSummary, Map, MapParams, MapSummary};
pub use prepare::{prepare, FreeSpace, PrepareParams, PreparedScan};
pub use scan::{Scan, TRAVERSABILITY};
pub use spill::{Evicted, Spill};
pub use transform::Transform;
pub use voxel::PointCloud;
