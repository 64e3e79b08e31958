//! Exact ground truth of surface points: class, traversability, friction.
//! The rules are stated on [`SurfaceTruth`]; this file implements them and the
//! nearest-surface lookup `truth_at`.

use super::classes::{class_is_traversable, SurfaceTruth};
use super::primitives::{Face, Shape};
use super::scene::{Scene, SurfaceRef};

/// How far to each side of a slab edge the walkable height is compared (m).
const EDGE_PROBE: f64 = 0.005;
/// How far outside a surface point visibility is probed (m): below any feature size.
const OUTSIDE: f64 = 1e-4;

impl Scene {
    /// The truth of a point known to lie on `surface`.
    pub(crate) fn truth_of(&self, surface: SurfaceRef, p: [f64; 3]) -> SurfaceTruth {
        match surface {
            SurfaceRef::Terrain => {
                let class = self.ground.class_at(p[0], p[1]);
                let traversable = class_is_traversable(class)
                    && self.terrain.slope(p[0], p[1]) <= self.robot.max_slope_rad
                    && !self.step_too_high_near(p[0], p[1]);
                SurfaceTruth { class, traversable, friction: self.ground.friction(class, p[0], p[1]) }
            }
            SurfaceRef::Solid { index, face } => {
                let prim = &self.primitives[index as usize];
                let traversable = prim.slab
                    && face == Face::Top
                    && class_is_traversable(prim.class)
                    && !self.step_too_high_near(p[0], p[1]);
                SurfaceTruth { class: prim.class, traversable, friction: self.ground.friction(prim.class, p[0], p[1]) }
            }
            SurfaceRef::Moving { kind, .. } => {
                let class = kind.class();
                SurfaceTruth { class, traversable: false, friction: self.ground.friction(class, p[0], p[1]) }
            }
        }
    }

    /// Whether a step higher than the robot's limit lies within its step window
    /// of `(x, y)`: the walkable height jumps across a slab edge by more than
    /// `max_step_m`. Edges hidden inside a taller slab, or shared by two slabs of
    /// equal height, have no jump and do not count.
    pub(crate) fn step_too_high_near(&self, x: f64, y: f64) -> bool {
        let w = self.robot.step_window_m;
        for i in self.grid.near_with_repeats([x - w, y - w], [x + w, y + w]) {
            let prim = &self.primitives[i as usize];
            let Shape::Box(slab) = &prim.shape else {
                continue;
            };
            if !prim.slab {
                continue;
            }
            for (e, n) in slab.nearest_edge_points(x, y) {
                if (e[0] - x).hypot(e[1] - y) > w {
                    continue;
                }
                let inner = self.ground_height(e[0] - EDGE_PROBE * n[0], e[1] - EDGE_PROBE * n[1]);
                let outer = self.ground_height(e[0] + EDGE_PROBE * n[0], e[1] + EDGE_PROBE * n[1]);
                if (inner - outer).abs() > self.robot.max_step_m {
                    return true;
                }
            }
        }
        false
    }

    /// Whether `p`, on the surface of solid `except` (or on the terrain, `None`)
    /// with outward normal `normal`, is hidden: just outside it, along the
    /// normal, lies the inside of another solid or the ground. That removes faces
    /// under the terrain, inside other solids and shared between touching solids,
    /// while coplanar faces side by side stay visible.
    pub(crate) fn hidden(&self, p: [f64; 3], normal: [f64; 3], except: Option<u32>) -> bool {
        let q = [p[0] + OUTSIDE * normal[0], p[1] + OUTSIDE * normal[1], p[2] + OUTSIDE * normal[2]];
        if except.is_some() && q[2] < self.terrain.height(q[0], q[1]) {
            return true;
        }
        let (cx, cy) = self.grid.geometry.cell_of(q[0], q[1]);
        self.grid
            .in_cell(cy * self.grid.geometry.nx + cx)
            .iter()
            .any(|&i| Some(i) != except && self.primitives[i as usize].shape.signed_distance(q) < 0.0)
    }

    /// The visible surface nearest to `p` within `tolerance`, with its distance.
    pub(crate) fn nearest_surface(&self, p: [f64; 3], tolerance: f64) -> Option<(SurfaceRef, f64)> {
        let mut best: Option<(SurfaceRef, f64)> = None;
        let h = self.terrain.height(p[0], p[1]);
        let [gx, gy] = self.terrain.gradient(p[0], p[1]);
        // Distance to the local tangent plane of the terrain.
        let terrain_distance = (p[2] - h).abs() / (1.0 + gx * gx + gy * gy).sqrt();
        let terrain_normal = self.terrain.normal(p[0], p[1]);
        if terrain_distance <= tolerance && !self.hidden([p[0], p[1], h], terrain_normal, None) {
            best = Some((SurfaceRef::Terrain, terrain_distance));
        }
        for i in self.grid.near([p[0] - tolerance, p[1] - tolerance], [p[0] + tolerance, p[1] + tolerance]) {
            let shape = &self.primitives[i as usize].shape;
            let distance = shape.signed_distance(p).abs();
            if distance > tolerance || best.is_some_and(|b| b.1 <= distance) {
                continue;
            }
            let face = shape.face_at(p);
            let on_surface = project_onto(shape, p);
            if !self.hidden(on_surface, outward_normal(shape, on_surface), Some(i)) {
                best = Some((SurfaceRef::Solid { index: i, face }, distance));
            }
        }
        best
    }

    /// The truth of the visible surface nearest to `p`, if within `tolerance`.
    pub(crate) fn truth_at(&self, p: [f64; 3], tolerance: f64) -> Option<SurfaceTruth> {
        let (surface, _) = self.nearest_surface(p, tolerance)?;
        let on = match surface {
            SurfaceRef::Terrain => [p[0], p[1], self.terrain.height(p[0], p[1])],
            SurfaceRef::Solid { index, .. } => project_onto(&self.primitives[index as usize].shape, p),
            // The static scene has none: `nearest_surface` never names one.
            SurfaceRef::Moving { .. } => p,
        };
        Some(self.truth_of(surface, on))
    }
}

/// The gradient of the shape's signed distance at `p` (central differences).
fn distance_gradient(shape: &Shape, p: [f64; 3]) -> [f64; 3] {
    let e = 1e-6;
    let mut g = [0.0; 3];
    for (k, gk) in g.iter_mut().enumerate() {
        let (mut a, mut b) = (p, p);
        a[k] += e;
        b[k] -= e;
        *gk = (shape.signed_distance(a) - shape.signed_distance(b)) / (2.0 * e);
    }
    g
}

/// Outward unit normal of the shape's surface at (or near) `p`.
pub(crate) fn outward_normal(shape: &Shape, p: [f64; 3]) -> [f64; 3] {
    let g = distance_gradient(shape, p);
    let n = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    if n < 1e-12 {
        return [0.0, 0.0, 1.0];
    }
    [g[0] / n, g[1] / n, g[2] / n]
}

/// The point of the shape's surface nearest to `p` (one Newton step along the
/// distance gradient, exact for boxes and cylinders near their faces).
fn project_onto(shape: &Shape, p: [f64; 3]) -> [f64; 3] {
    let d0 = shape.signed_distance(p);
    if d0 == 0.0 {
        return p;
    }
    let g = distance_gradient(shape, p);
    let n2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
    if n2 < 1e-12 {
        return p;
    }
    [p[0] - d0 * g[0] / n2, p[1] - d0 * g[1] / n2, p[2] - d0 * g[2] / n2]
}
