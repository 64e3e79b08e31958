//! Roughness: scatter of the heights about the local plane.
//!
//! For each known cell, the known cells within `estimation_radius` are taken
//! as 3-D points; the plane passes through their mean with the cell's normal,
//! and the roughness is the standard deviation (`n − 1` denominator) of the
//! signed point-to-plane distances. Score `r = 1 − ρ/ρ_crit` if `ρ < ρ_crit`,
//! else 0.
//!
//! With a single point the `n − 1` formula is undefined; a plane through one
//! point fits it exactly, so the roughness is 0 there (the original would
//! produce `NaN` for such an isolated cell).

use serde::Deserialize;

use crate::error::{require_positive, Result};
use crate::filters::normals::NormalField;
use crate::filters::{critical_score, per_cell_with_scratch};
use crate::grid::GridLayer;
use crate::neighborhood::CircleOffsets;

/// Parameters of the roughness filter (YAML section `roughness`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoughnessParams {
    /// Radius of the neighbourhood (m).
    pub estimation_radius: f64,
    /// ρ_crit: the largest roughness the robot tolerates (m).
    pub critical_value: f64,
}

impl RoughnessParams {
    pub fn validate(&self) -> Result<()> {
        require_positive("roughness.estimation_radius", self.estimation_radius)?;
        require_positive("roughness.critical_value", self.critical_value)
    }
}

/// Roughness of every known cell, using the normals of the normal filter.
///
/// `normals` must be computed on the same grid as `elevation`; cells whose
/// normal is unknown get an unknown roughness.
pub fn roughness(elevation: &GridLayer, normals: &NormalField, estimation_radius: f64) -> GridLayer {
    let geometry = *elevation.geometry();
    let circle = CircleOffsets::new(estimation_radius, geometry.resolution());
    let heights = elevation.values();
    let normal_values = normals.normals();
    let same_grid = normals.geometry() == elevation.geometry();
    let values = per_cell_with_scratch(&geometry, f32::NAN, |ix, iy, points: &mut Vec<_>| {
        let i = geometry.index(ix, iy);
        if !same_grid || !heights[i].is_finite() {
            return f32::NAN;
        }
        let n = normal_values[i].map(|c| c as f64);
        if !n.iter().all(|c| c.is_finite()) {
            return f32::NAN;
        }
        circle.known_points(elevation, ix, iy, points);
        plane_residual_std(points, n) as f32
    });
    GridLayer::from_sized(geometry, values)
}

/// Sample standard deviation (`n − 1`) of the distances of `points` to the
/// plane through their mean with unit normal `normal`; 0 for fewer than 2 points.
pub fn plane_residual_std(points: &[[f64; 3]], normal: [f64; 3]) -> f64 {
    if points.len() < 2 {
        return 0.0;
    }
    let n = points.len() as f64;
    let mut mean = [0.0; 3];
    for p in points {
        for k in 0..3 {
            mean[k] += p[k] / n;
        }
    }
    // The plane passes through the mean, so the distances have zero mean.
    let sum_sq: f64 = points
        .iter()
        .map(|p| {
            let d = (p[0] - mean[0]) * normal[0] + (p[1] - mean[1]) * normal[1] + (p[2] - mean[2]) * normal[2];
            d * d
        })
        .sum();
    (sum_sq / (n - 1.0)).sqrt()
}

/// Roughness score per cell.
pub fn roughness_score(roughness: &GridLayer, params: &RoughnessParams) -> GridLayer {
    let values = roughness.values().iter().map(|&r| critical_score(r, params.critical_value)).collect();
    GridLayer::from_sized(*roughness.geometry(), values)
}
