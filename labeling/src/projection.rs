//! Projection of the traversability grid into a camera image.
//!
//! Every pixel `(u, v)` with a valid depth `d` is back-projected through the
//! pinhole model, `p_cam = ((u − cx)·d/fx, (v − cy)·d/fy, d)` in the optical
//! frame (x right, y down, z forward), moved to the map frame with the camera
//! pose, and looked up in the grid cell containing its `(x, y)`. The pixel
//! gets 1 if that cell's score is above the map's threshold, 0 if not, and
//! 255 (unknown) if the depth is invalid (0, negative or not finite), the
//! point falls outside the grid, or the cell's elevation is unknown.
//!
//! Like the original, the lookup ignores the point's height by default: a
//! pixel on a wall or a tree takes the label of the ground cell below it
//! (the semantic AND then removes most such false positives).
//! `max_height_difference` turns on a height check: a pixel whose point is
//! farther than that from the cell's elevation is unknown instead.
//! The original also wrote 0 rather than "unknown" for pixels without a
//! label; `unknown_as_untraversable` reproduces that.

use mlmap_core::Transform;
use rayon::prelude::*;
use serde::Deserialize;

use crate::error::{require_len, require_positive, LabelingError, Result};
use crate::traversability::TraversabilityMap;

/// Label of a traversable pixel.
pub const TRAVERSABLE: u8 = 1;
/// Label of an untraversable pixel.
pub const UNTRAVERSABLE: u8 = 0;
/// Label of a pixel without information.
pub const UNKNOWN: u8 = 255;

/// Pinhole intrinsics in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraIntrinsics {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
}

impl CameraIntrinsics {
    /// KITTI odometry left colour camera (sequences 04–10), as hard-coded in the original.
    pub const KITTI: CameraIntrinsics = CameraIntrinsics { fx: 707.0912, fy: 707.0912, cx: 601.8873, cy: 183.1104 };

    pub fn validate(&self) -> Result<()> {
        require_positive("fx", self.fx)?;
        require_positive("fy", self.fy)?;
        for (name, c) in [("cx", self.cx), ("cy", self.cy)] {
            if !c.is_finite() {
                return Err(LabelingError::InvalidParameter { name, value: c.to_string(), reason: "must be finite" });
            }
        }
        Ok(())
    }
}

/// A depth image in metres, row-major; 0 marks an invalid pixel.
#[derive(Clone, Copy, Debug)]
pub struct DepthImage<'a> {
    width: usize,
    height: usize,
    metres: &'a [f32],
}

impl<'a> DepthImage<'a> {
    pub fn new(width: usize, height: usize, metres: &'a [f32]) -> Result<Self> {
        require_len("depth image pixels", width * height, metres.len())?;
        Ok(DepthImage { width, height, metres })
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    pub fn metres(&self) -> &'a [f32] {
        self.metres
    }
}

/// Depth in metres from a 16-bit depth PNG: `raw / units_per_metre`
/// (1000 for millimetres); 0 and 65535 become 0 (invalid), as in the original.
pub fn depth_from_u16(raw: &[u16], units_per_metre: f64) -> Result<Vec<f32>> {
    require_positive("units_per_metre", units_per_metre)?;
    Ok(raw.iter().map(|&r| if r == 0 || r == u16::MAX { 0.0 } else { (r as f64 / units_per_metre) as f32 }).collect())
}

/// Options of the projection (YAML section `projection`).
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProjectionOptions {
    /// If set (m), pixels whose point lies farther than this from the cell's elevation are unknown.
    pub max_height_difference: Option<f64>,
    /// Write 0 instead of 255 for pixels without a label (the original's output).
    pub unknown_as_untraversable: bool,
}

impl ProjectionOptions {
    pub fn validate(&self) -> Result<()> {
        match self.max_height_difference {
            Some(d) => require_positive("projection.max_height_difference", d),
            None => Ok(()),
        }
    }
}

/// The traversability score seen by each pixel (`NaN` = no score), before thresholding.
pub fn project_scores(
    map: &TraversabilityMap,
    depth: &DepthImage,
    intrinsics: &CameraIntrinsics,
    camera_to_map: &Transform,
    options: &ProjectionOptions,
) -> Result<Vec<f32>> {
    intrinsics.validate()?;
    options.validate()?;
    let geometry = map.geometry();
    let scores = map.traversability.values();
    let heights = map.elevation.values();
    let width = depth.width.max(1);
    let mut out = vec![f32::NAN; depth.metres.len()];
    out.par_chunks_mut(width).zip(depth.metres.par_chunks(width)).enumerate().for_each(|(v, (out_row, depth_row))| {
        let y_factor = (v as f64 - intrinsics.cy) / intrinsics.fy;
        for (u, (score, &d)) in out_row.iter_mut().zip(depth_row).enumerate() {
            if !(d.is_finite() && d > 0.0) {
                continue;
            }
            let d = d as f64;
            let camera_point = [(u as f64 - intrinsics.cx) / intrinsics.fx * d, y_factor * d, d];
            let p = camera_to_map.apply(camera_point);
            let Some(i) = geometry.index_of(p[0], p[1]) else {
                continue;
            };
            if let Some(tolerance) = options.max_height_difference {
                let off_surface = (p[2] - heights[i] as f64).abs();
                // A NaN elevation gives a NaN distance and leaves the pixel unknown.
                if off_surface.is_nan() || off_surface > tolerance {
                    continue;
                }
            }
            *score = scores[i];
        }
    });
    Ok(out)
}

/// Label image (1 traversable, 0 untraversable, 255 unknown) of one camera frame.
///
/// `camera_to_map` maps the optical frame (x right, y down, z forward) to the map frame.
pub fn project_traversability(
    map: &TraversabilityMap,
    depth: &DepthImage,
    intrinsics: &CameraIntrinsics,
    camera_to_map: &Transform,
    options: &ProjectionOptions,
) -> Result<Vec<u8>> {
    let scores = project_scores(map, depth, intrinsics, camera_to_map, options)?;
    let unknown = if options.unknown_as_untraversable { UNTRAVERSABLE } else { UNKNOWN };
    let threshold = map.threshold;
    Ok(scores
        .iter()
        .map(|&t| {
            if t.is_nan() {
                unknown
            } else if t as f64 > threshold {
                TRAVERSABLE
            } else {
                UNTRAVERSABLE
            }
        })
        .collect())
}
