//! Surface normals by principal component analysis of the neighbourhood.
//!
//! For every known cell, the known cells whose centres lie within `radius`
//! are taken as 3-D points (cell centre, height). The normal is the
//! eigenvector of their covariance with the smallest eigenvalue, turned to
//! point up. With fewer than 3 points, or points that do not span a plane
//! (collinear or coincident), the normal is +z: no evidence of a slope.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use serde::Deserialize;

use crate::error::{require_positive, Result};
use crate::filters::per_cell_with_scratch;
use crate::grid::{GridGeometry, GridLayer};
use crate::neighborhood::CircleOffsets;

/// Parameters of the normal estimation (YAML section `surface_normals`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceNormalParams {
    /// Radius of the PCA neighbourhood (m).
    pub radius: f64,
}

impl SurfaceNormalParams {
    pub fn validate(&self) -> Result<()> {
        require_positive("surface_normals.radius", self.radius)
    }
}

/// The normal `+z` used whenever no plane can be fitted.
pub const UP: [f64; 3] = [0.0, 0.0, 1.0];

/// Second-smallest eigenvalue, relative to the largest, below which the points
/// are taken as collinear. Far below any real cell spacing, far above rounding.
const DEGENERATE_RATIO: f64 = 1e-10;

/// QR sweeps allowed to the eigen-decomposition; a 3×3 matrix converges in a
/// handful, and a bound keeps a pathological neighbourhood from hanging a run.
const MAX_EIGEN_ITERATIONS: usize = 100;

/// One unit normal per cell; `[NaN; 3]` where the elevation is unknown.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalField {
    geometry: GridGeometry,
    normals: Vec<[f32; 3]>,
}

impl NormalField {
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// Row-major normals.
    pub fn normals(&self) -> &[[f32; 3]] {
        &self.normals
    }

    /// Normal of cell `(ix, iy)`; `None` outside the grid.
    pub fn get(&self, ix: usize, iy: usize) -> Option<[f32; 3]> {
        let [nx, ny] = self.geometry.size();
        (ix < nx && iy < ny).then(|| self.normals[self.geometry.index(ix, iy)])
    }

    /// The z components as a layer (the cosine of the slope angle).
    pub fn z_layer(&self) -> GridLayer {
        let values = self.normals.iter().map(|n| n[2]).collect();
        GridLayer::from_sized(self.geometry, values)
    }
}

/// Normals of every known cell of `elevation`, from the known cells within `radius`.
pub fn surface_normals(elevation: &GridLayer, radius: f64) -> NormalField {
    let geometry = *elevation.geometry();
    let circle = CircleOffsets::new(radius, geometry.resolution());
    let values = elevation.values();
    let normals = per_cell_with_scratch(&geometry, [f32::NAN; 3], |ix, iy, points: &mut Vec<_>| {
        if !values[geometry.index(ix, iy)].is_finite() {
            return [f32::NAN; 3];
        }
        circle.known_points(elevation, ix, iy, points);
        plane_normal(points).map(|c| c as f32)
    });
    NormalField { geometry, normals }
}

/// Upward unit normal of the least-squares plane through `points`.
///
/// Returns +z for fewer than 3 points or points that do not span a plane.
pub fn plane_normal(points: &[[f64; 3]]) -> [f64; 3] {
    if points.len() < 3 {
        return UP;
    }
    let n = points.len() as f64;
    let mean = points.iter().map(|p| Vector3::from(*p)).sum::<Vector3<f64>>() / n;
    let cov: Matrix3<f64> = points
        .iter()
        .map(|p| {
            let d = Vector3::from(*p) - mean;
            d * d.transpose()
        })
        .sum();
    let Some(eigen) = SymmetricEigen::try_new(cov, f64::EPSILON, MAX_EIGEN_ITERATIONS) else {
        return UP;
    };
    // nalgebra leaves the eigenvalues unsorted.
    let values = &eigen.eigenvalues;
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| values[i].total_cmp(&values[j]));
    let (middle, largest) = (values[order[1]], values[order[2]]);
    if largest <= 0.0 || middle <= DEGENERATE_RATIO * largest {
        return UP;
    }
    let v = eigen.eigenvectors.column(order[0]);
    let norm = v.norm();
    if !(norm > 0.0 && norm.is_finite()) {
        return UP;
    }
    let sign = if v[2] < 0.0 { -1.0 } else { 1.0 };
    v.map(|c| sign * c / norm).into()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn too_few_or_collinear_points_give_up() {
        assert_eq!(plane_normal(&[[0.0, 0.0, 0.0], [1.0, 0.0, 1.0]]), UP);
        let line = [[0.0, 0.0, 0.0], [1.0, 0.0, 1.0], [2.0, 0.0, 2.0]];
        assert_eq!(plane_normal(&line), UP);
    }

    #[test]
    fn tilted_triangle_has_its_analytic_normal() {
        // Plane z = x: normal (−1, 0, 1)/√2.
        let pts = [[0.0, 0.0, 0.0], [1.0, 0.0, 1.0], [0.0, 1.0, 0.0]];
        let n = plane_normal(&pts);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((n[0] + h).abs() < 1e-12 && n[1].abs() < 1e-12 && (n[2] - h).abs() < 1e-12);
    }
}
