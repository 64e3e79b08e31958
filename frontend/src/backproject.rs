//! Back-projection of a segmented depth image into a labelled [`Scan`].

use mlmap_core::TRAVERSABILITY;
use mlmap_core::{Scan, Transform};

use crate::segmenter::Segmentation;

/// Pinhole intrinsics of the optical frame (x right, y down, z forward).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
}

/// Errors of [`backproject`].
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum BackprojectError {
    #[error("depth has {got} values, expected {expected} for the {width}×{height} segmentation")]
    DepthSize { got: usize, expected: usize, width: usize, height: usize },
    #[error("stride must be at least 1")]
    ZeroStride,
    #[error("invalid intrinsics {0:?}: fx and fy must be finite and non-zero")]
    Intrinsics(Intrinsics),
}

/// Turns every `stride`-th pixel (in both directions) with a finite depth
/// `> 0` into a point of a [`Scan`] in the camera's optical frame, with its
/// arg-max class in `labels` and its traversable probability in
/// `traversability`. `depth` is along the optical axis in metres, row-major
/// like the segmentation; `pose` maps the optical frame to the map frame and
/// becomes the scan's `to_map` (its translation the sensor origin).
pub fn backproject(
    segmentation: &Segmentation,
    depth: &[f32],
    intrinsics: Intrinsics,
    pose: Transform,
    stride: usize,
) -> Result<Scan, BackprojectError> {
    let (w, h) = (segmentation.width, segmentation.height);
    if depth.len() != w * h {
        return Err(BackprojectError::DepthSize { got: depth.len(), expected: w * h, width: w, height: h });
    }
    if stride == 0 {
        return Err(BackprojectError::ZeroStride);
    }
    let Intrinsics { fx, fy, cx, cy } = intrinsics;
    if !(fx.is_finite() && fy.is_finite() && cx.is_finite() && cy.is_finite()) || fx == 0.0 || fy == 0.0 {
        return Err(BackprojectError::Intrinsics(intrinsics));
    }
    let mut points = Vec::new();
    let mut labels = Vec::new();
    let mut traversability = Vec::new();
    for v in (0..h).step_by(stride) {
        let y = (v as f64 - cy) / fy;
        for u in (0..w).step_by(stride) {
            let i = v * w + u;
            let d = depth[i];
            if !(d.is_finite() && d > 0.0) {
                continue;
            }
            let x = (u as f64 - cx) / fx;
            let z = d as f64;
            points.push([(x * z) as f32, (y * z) as f32, d]);
            labels.push(segmentation.classes[i] as u32);
            traversability.push(segmentation.traversable_probability[i]);
        }
    }
    let mut scan = Scan::in_sensor_frame(points, pose);
    scan.labels = Some(labels);
    scan.set_field(TRAVERSABILITY, Some(traversability));
    Ok(scan)
}
