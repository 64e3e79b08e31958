//! Sparse kernel integration: the per-scan sums `Σ_i k(|x − x_i|)·payload_i`
//! for every cell `x` that a training point reaches, folded into a layer grid.
//!
//! Work is grouped by target block; each block is updated by one task, with
//! its points in increasing index order, so the result is bit-identical for
//! any number of threads.
//!
//! A fold is asked for with [`Folds`] (`folds`), planned once per point set
//! and scan (`plan`: the (block, point) pairs grouped by block, [`PlanCache`])
//! and run block by block (`fold`: the per-block kernel loops); `reach` is the
//! support geometry both use. `free_field` integrates beams' free segments
//! against the kernel for dense free space (`line_kernel`: the kernel's line integral).

mod fold;
mod folds;
mod free_field;
mod free_stencil;
mod line_kernel;
mod plan;
mod reach;

pub use folds::{integrate, Evidence, FoldRequest, FoldTarget, Folds, FreeSpaceTerm};
pub use free_field::FreeField;
pub use line_kernel::LineKernel;
pub use plan::{Plan, PlanCache};
pub use reach::{check_support, MAX_BLOCKS_PER_AXIS};

use crate::compat::Compat;

/// Which (point, cell) pairs contribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Support {
    /// Every point within `ell` of a cell centre, once. Only blocks that get
    /// evidence are allocated.
    Exact,
    /// LA3DM: a point reaches only the cells of its own block(s) (closed
    /// boxes: a point on a face is in both blocks) and their 6 face
    /// neighbours; every such block is allocated, evidence or not.
    La3dm,
}

impl From<Compat> for Support {
    /// The support each inference mode uses.
    fn from(compat: Compat) -> Self {
        match compat {
            Compat::Exact => Support::Exact,
            Compat::La3dm => Support::La3dm,
        }
    }
}

/// What one integration did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct IntegrateReport {
    pub pairs: usize,
    pub blocks_touched: usize,
    pub blocks_created: usize,
}

/// Squared distance with the one association every caller uses, so the sparse
/// loops and brute-force checks agree to the bit.
#[inline(always)]
pub fn dist_sq(dx: f32, dy: f32, dz: f32) -> f32 {
    (dz * dz + dy * dy) + dx * dx
}
