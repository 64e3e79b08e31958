//! Ground truth denser than per-point labels: what the voxel and reprojection
//! protocols score a map against. A world that has it (the synthetic one)
//! implements [`WorldTruth`]; the protocols see nothing else of it.

use crate::error::DatasetError;
use crate::frame::RgbdFrame;

/// A point on a true surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceSample {
    pub point: [f32; 3],
    pub traversable: bool,
    /// The true scalar field there (friction); `NaN` where there is none.
    pub field: f32,
}

/// A camera frame with the exact truth as its label channels
/// (`frame.traversability`: 1, 0, `NaN` where unknown) and the single-frame
/// segmentation's traversability per pixel, on the same scale.
#[derive(Clone, Debug)]
pub struct TruthFrame {
    pub frame: RgbdFrame,
    pub segmentation: Vec<f32>,
}

/// A world with exact dense ground truth.
pub trait WorldTruth: Send + Sync {
    /// Points about `spacing` metres apart on every true surface.
    fn surface_samples(&self, spacing: f64) -> Vec<SurfaceSample>;

    /// Number of camera frames with per-pixel truth; valid indices are `0..truth_frames()`.
    fn truth_frames(&self) -> usize;

    fn truth_frame(&self, i: usize) -> Result<TruthFrame, DatasetError>;
}
