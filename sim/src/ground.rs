//! What the terrain is made of where: the road band, the gravel path, mud
//! patches and grass everywhere else; and the friction of every material.

use super::classes::{class, CLASSES};
use super::grid::{CullGrid, GridGeometry};
use super::hash::value_noise2;

/// A mud patch: an ellipse turned by `angle`.
#[derive(Clone, Debug)]
pub(crate) struct MudPatch {
    pub center: [f64; 2],
    pub radii: [f64; 2],
    pub angle: f64,
}

impl MudPatch {
    fn contains(&self, x: f64, y: f64) -> bool {
        let (dx, dy) = (x - self.center[0], y - self.center[1]);
        let (c, s) = (self.angle.cos(), self.angle.sin());
        let u = (c * dx + s * dy) / self.radii[0];
        let v = (-s * dx + c * dy) / self.radii[1];
        u * u + v * v <= 1.0
    }
}

/// The material map of the terrain surface.
#[derive(Clone, Debug)]
pub(crate) struct GroundMap {
    pub road_half_width: f64,
    /// Centre line of the gravel path as a dense polyline.
    path: Vec<[f64; 2]>,
    path_half_width: f64,
    path_grid: CullGrid,
    pub muds: Vec<MudPatch>,
    friction_key: u64,
}

/// Amplitude of the smooth friction variation within a material, and its scale (m).
const FRICTION_VARIATION: f64 = 0.03;
const FRICTION_SCALE: f64 = 3.0;

impl GroundMap {
    pub(crate) fn new(
        road_half_width: f64,
        path: Vec<[f64; 2]>,
        path_half_width: f64,
        muds: Vec<MudPatch>,
        friction_key: u64,
    ) -> Self {
        let segments: Vec<([f64; 2], [f64; 2])> = path
            .windows(2)
            .map(|w| {
                let lo = [w[0][0].min(w[1][0]) - path_half_width, w[0][1].min(w[1][1]) - path_half_width];
                let hi = [w[0][0].max(w[1][0]) + path_half_width, w[0][1].max(w[1][1]) + path_half_width];
                (lo, hi)
            })
            .collect();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for (a, b) in &segments {
            for k in 0..2 {
                lo[k] = lo[k].min(a[k]);
                hi[k] = hi[k].max(b[k]);
            }
        }
        if segments.is_empty() {
            (lo, hi) = ([0.0; 2], [1.0; 2]);
        }
        let path_grid = CullGrid::build(GridGeometry::covering(lo, hi, 2.0), &segments);
        GroundMap { road_half_width, path, path_half_width, path_grid, muds, friction_key }
    }

    /// Distance from `(x, y)` to the path centre line, if within `limit`.
    pub(crate) fn distance_to_path(&self, x: f64, y: f64, limit: f64) -> Option<f64> {
        let g = &self.path_grid.geometry;
        let max = g.max();
        if x < g.min[0] - limit || y < g.min[1] - limit || x > max[0] + limit || y > max[1] + limit {
            return None;
        }
        self.path_grid
            .near_with_repeats([x - limit, y - limit], [x + limit, y + limit])
            .map(|i| segment_distance([x, y], self.path[i as usize], self.path[i as usize + 1]))
            .filter(|&d| d <= limit)
            .min_by(f64::total_cmp)
    }

    /// The class of the terrain surface at `(x, y)`.
    pub(crate) fn class_at(&self, x: f64, y: f64) -> u32 {
        if y.abs() < self.road_half_width {
            class::ROAD
        } else if self.distance_to_path(x, y, self.path_half_width).is_some() {
            class::GRAVEL
        } else if self.muds.iter().any(|m| m.contains(x, y)) {
            class::MUD
        } else {
            class::TERRAIN
        }
    }

    /// Friction coefficient of `class` at `(x, y)`, NaN for classes without one.
    pub(crate) fn friction(&self, class: u32, x: f64, y: f64) -> f32 {
        match CLASSES.get(class as usize).and_then(|c| c.friction) {
            Some(mean) => {
                let s = 1.0 / FRICTION_SCALE;
                let wiggle = FRICTION_VARIATION * value_noise2(self.friction_key, x * s, y * s).clamp(-1.0, 1.0);
                (mean as f64 + wiggle) as f32
            }
            None => f32::NAN,
        }
    }
}

fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let ap = [p[0] - a[0], p[1] - a[1]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if len2 > 0.0 { ((ap[0] * ab[0] + ap[1] * ab[1]) / len2).clamp(0.0, 1.0) } else { 0.0 };
    ((ap[0] - t * ab[0]).powi(2) + (ap[1] - t * ab[1]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_follow_the_map_and_friction_stays_near_the_material_mean() {
        let muds = vec![MudPatch { center: [10.0, 8.0], radii: [2.0, 1.0], angle: 0.0 }];
        let map = GroundMap::new(3.5, vec![[0.0, 3.0], [0.0, 10.0], [20.0, 10.0]], 1.2, muds, 5);
        assert_eq!(map.class_at(5.0, 1.0), class::ROAD);
        assert_eq!(map.class_at(0.5, 6.0), class::GRAVEL);
        assert_eq!(map.class_at(10.0, 10.9), class::GRAVEL);
        assert_eq!(map.class_at(11.5, 8.0), class::MUD);
        assert_eq!(map.class_at(5.0, 15.0), class::TERRAIN);
        let f = map.friction(class::MUD, 11.0, 8.0);
        assert!((f - 0.2).abs() <= 0.031, "{f}");
        assert!(map.friction(class::BUILDING, 0.0, 0.0).is_nan());
    }
}
