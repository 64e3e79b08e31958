//! Analytic solids the scene is built from: boxes turned about the vertical
//! (buildings, walls, cars, sidewalk slabs, curbs, stair treads), vertical
//! cylinders (poles, trunks) and axis-aligned ellipsoids (tree crowns, bushes).
//! Each answers ray intersection, distance to its surface and surface sampling.

/// Which face of a solid a surface point is on: only a `Top` can be walked on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Face {
    Top,
    Side,
    Bottom,
}

impl Face {
    /// Top or bottom where the vertical excess wins (by the upper half), else side.
    fn of(vertical: bool, upper: bool) -> Face {
        match (vertical, upper) {
            (true, true) => Face::Top,
            (true, false) => Face::Bottom,
            (false, _) => Face::Side,
        }
    }
}

/// A ray hit on a solid: distance along the ray, outward unit normal, face.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SolidHit {
    pub t: f64,
    pub normal: [f64; 3],
    pub face: Face,
}

/// Hits closer than this to the ray origin are ignored (m).
const T_MIN: f64 = 1e-9;

/// A box with half extents `half`, turned by `yaw` about the vertical through `center`.
#[derive(Clone, Debug)]
pub(crate) struct OrientedBox {
    pub center: [f64; 3],
    pub half: [f64; 3],
    cos: f64,
    sin: f64,
}

impl OrientedBox {
    pub(crate) fn new(center: [f64; 3], half: [f64; 3], yaw: f64) -> Self {
        OrientedBox { center, half, cos: yaw.cos(), sin: yaw.sin() }
    }

    /// Axis-aligned box from its corners.
    pub(crate) fn from_bounds(lo: [f64; 3], hi: [f64; 3]) -> Self {
        let center = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (lo[2] + hi[2]) / 2.0];
        let half = [(hi[0] - lo[0]) / 2.0, (hi[1] - lo[1]) / 2.0, (hi[2] - lo[2]) / 2.0];
        OrientedBox::new(center, half, 0.0)
    }

    pub(crate) fn top(&self) -> f64 {
        self.center[2] + self.half[2]
    }

    /// World point → box frame (origin at the centre, axes along the box edges).
    pub(crate) fn to_local(&self, p: [f64; 3]) -> [f64; 3] {
        let (dx, dy) = (p[0] - self.center[0], p[1] - self.center[1]);
        [self.cos * dx + self.sin * dy, -self.sin * dx + self.cos * dy, p[2] - self.center[2]]
    }

    fn dir_to_local(&self, d: [f64; 3]) -> [f64; 3] {
        [self.cos * d[0] + self.sin * d[1], -self.sin * d[0] + self.cos * d[1], d[2]]
    }

    pub(crate) fn to_world(&self, q: [f64; 3]) -> [f64; 3] {
        let v = self.dir_to_world(q);
        [v[0] + self.center[0], v[1] + self.center[1], v[2] + self.center[2]]
    }

    pub(crate) fn dir_to_world(&self, v: [f64; 3]) -> [f64; 3] {
        [self.cos * v[0] - self.sin * v[1], self.sin * v[0] + self.cos * v[1], v[2]]
    }

    /// Whether `(x, y)` lies within the footprint (borders included).
    pub(crate) fn footprint_contains(&self, x: f64, y: f64) -> bool {
        let q = self.to_local([x, y, self.center[2]]);
        q[0].abs() <= self.half[0] && q[1].abs() <= self.half[1]
    }

    /// The four footprint edges as (nearest point to `(x, y)`, outward normal), in world xy.
    pub(crate) fn nearest_edge_points(&self, x: f64, y: f64) -> [([f64; 2], [f64; 2]); 4] {
        let q = self.to_local([x, y, self.center[2]]);
        let [hx, hy, _] = self.half;
        let local = [
            ([hx, q[1].clamp(-hy, hy)], [1.0, 0.0]),
            ([-hx, q[1].clamp(-hy, hy)], [-1.0, 0.0]),
            ([q[0].clamp(-hx, hx), hy], [0.0, 1.0]),
            ([q[0].clamp(-hx, hx), -hy], [0.0, -1.0]),
        ];
        local.map(|(p, n)| {
            let w = self.to_world([p[0], p[1], 0.0]);
            let nw = self.dir_to_world([n[0], n[1], 0.0]);
            ([w[0], w[1]], [nw[0], nw[1]])
        })
    }

    pub(crate) fn footprint_bounds(&self) -> ([f64; 2], [f64; 2]) {
        let ex = self.half[0] * self.cos.abs() + self.half[1] * self.sin.abs();
        let ey = self.half[0] * self.sin.abs() + self.half[1] * self.cos.abs();
        ([self.center[0] - ex, self.center[1] - ey], [self.center[0] + ex, self.center[1] + ey])
    }

    pub(crate) fn intersect(&self, o: [f64; 3], d: [f64; 3]) -> Option<SolidHit> {
        let lo = self.to_local(o);
        let ld = self.dir_to_local(d);
        let (mut t_near, mut t_far) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut axis = 0;
        for a in 0..3 {
            if ld[a].abs() < 1e-15 {
                if lo[a].abs() > self.half[a] {
                    return None;
                }
                continue;
            }
            let t1 = (-self.half[a] - lo[a]) / ld[a];
            let t2 = (self.half[a] - lo[a]) / ld[a];
            let (ta, tb) = if t1 < t2 { (t1, t2) } else { (t2, t1) };
            if ta > t_near {
                t_near = ta;
                axis = a;
            }
            t_far = t_far.min(tb);
        }
        if t_near > t_far || t_near < T_MIN {
            return None;
        }
        let mut n = [0.0; 3];
        n[axis] = -ld[axis].signum();
        let face = match (axis, n[2] > 0.0) {
            (2, true) => Face::Top,
            (2, false) => Face::Bottom,
            _ => Face::Side,
        };
        Some(SolidHit { t: t_near, normal: self.dir_to_world(n), face })
    }

    fn signed_distance(&self, p: [f64; 3]) -> f64 {
        let q = self.to_local(p);
        let e = [q[0].abs() - self.half[0], q[1].abs() - self.half[1], q[2].abs() - self.half[2]];
        let outside = (e[0].max(0.0).powi(2) + e[1].max(0.0).powi(2) + e[2].max(0.0).powi(2)).sqrt();
        outside + e[0].max(e[1]).max(e[2]).min(0.0)
    }

    fn face_at(&self, p: [f64; 3]) -> Face {
        let q = self.to_local(p);
        let e = [q[0].abs() - self.half[0], q[1].abs() - self.half[1], q[2].abs() - self.half[2]];
        Face::of(e[2] >= e[0] && e[2] >= e[1], q[2] > 0.0)
    }

    fn sample_surface(&self, spacing: f64, out: &mut Vec<([f64; 3], Face)>) {
        let h = self.half;
        // (fixed axis, sign, the two spanning axes)
        let faces = [(2, 1.0, 0, 1), (2, -1.0, 0, 1), (0, 1.0, 1, 2), (0, -1.0, 1, 2), (1, 1.0, 0, 2), (1, -1.0, 0, 2)];
        for (fixed, sign, a, b) in faces {
            let na = ((2.0 * h[a] / spacing).ceil() as usize).max(1);
            let nb = ((2.0 * h[b] / spacing).ceil() as usize).max(1);
            let face = match (fixed, sign > 0.0) {
                (2, true) => Face::Top,
                (2, false) => Face::Bottom,
                _ => Face::Side,
            };
            for i in 0..na {
                for j in 0..nb {
                    let mut q = [0.0; 3];
                    q[fixed] = sign * h[fixed];
                    q[a] = -h[a] + (i as f64 + 0.5) * 2.0 * h[a] / na as f64;
                    q[b] = -h[b] + (j as f64 + 0.5) * 2.0 * h[b] / nb as f64;
                    out.push((self.to_world(q), face));
                }
            }
        }
    }
}

/// A vertical cylinder with axis through `(x, y)` from `z0` to `z1`.
#[derive(Clone, Debug)]
pub(crate) struct Cylinder {
    pub x: f64,
    pub y: f64,
    pub radius: f64,
    pub z0: f64,
    pub z1: f64,
}

impl Cylinder {
    fn intersect(&self, o: [f64; 3], d: [f64; 3]) -> Option<SolidHit> {
        let (ox, oy) = (o[0] - self.x, o[1] - self.y);
        let mut best: Option<SolidHit> = None;
        let mut keep = |hit: SolidHit| {
            if hit.t >= T_MIN && best.is_none_or(|b| hit.t < b.t) {
                best = Some(hit);
            }
        };
        let a = d[0] * d[0] + d[1] * d[1];
        if a > 1e-15 {
            let b = ox * d[0] + oy * d[1];
            let c = ox * ox + oy * oy - self.radius * self.radius;
            let disc = b * b - a * c;
            if disc >= 0.0 {
                let t = (-b - disc.sqrt()) / a;
                let z = o[2] + t * d[2];
                if z >= self.z0 && z <= self.z1 {
                    let (px, py) = (ox + t * d[0], oy + t * d[1]);
                    let n = (px * px + py * py).sqrt().max(1e-15);
                    keep(SolidHit { t, normal: [px / n, py / n, 0.0], face: Face::Side });
                }
            }
        }
        if d[2].abs() > 1e-15 {
            for (z, face, nz) in [(self.z1, Face::Top, 1.0), (self.z0, Face::Bottom, -1.0)] {
                if (d[2] < 0.0) != (nz > 0.0) {
                    continue;
                }
                let t = (z - o[2]) / d[2];
                let (px, py) = (ox + t * d[0], oy + t * d[1]);
                if px * px + py * py <= self.radius * self.radius {
                    keep(SolidHit { t, normal: [0.0, 0.0, nz], face });
                }
            }
        }
        best
    }

    fn radial_and_vertical_excess(&self, p: [f64; 3]) -> (f64, f64) {
        let radial = ((p[0] - self.x).powi(2) + (p[1] - self.y).powi(2)).sqrt() - self.radius;
        let mid = 0.5 * (self.z0 + self.z1);
        let vertical = (p[2] - mid).abs() - 0.5 * (self.z1 - self.z0);
        (radial, vertical)
    }

    fn signed_distance(&self, p: [f64; 3]) -> f64 {
        let (r, v) = self.radial_and_vertical_excess(p);
        r.max(v).min(0.0) + (r.max(0.0).powi(2) + v.max(0.0).powi(2)).sqrt()
    }

    fn face_at(&self, p: [f64; 3]) -> Face {
        let (r, v) = self.radial_and_vertical_excess(p);
        Face::of(v >= r, p[2] > 0.5 * (self.z0 + self.z1))
    }

    fn sample_surface(&self, spacing: f64, out: &mut Vec<([f64; 3], Face)>) {
        let around = ((std::f64::consts::TAU * self.radius / spacing).ceil() as usize).max(6);
        let up = (((self.z1 - self.z0) / spacing).ceil() as usize).max(1);
        for k in 0..up {
            let z = self.z0 + (k as f64 + 0.5) * (self.z1 - self.z0) / up as f64;
            for i in 0..around {
                let a = std::f64::consts::TAU * i as f64 / around as f64;
                out.push(([self.x + self.radius * a.cos(), self.y + self.radius * a.sin(), z], Face::Side));
            }
        }
        let rings = ((self.radius / spacing).ceil() as usize).max(1);
        for k in 0..rings {
            let r = (k as f64 + 0.5) * self.radius / rings as f64;
            let n = ((std::f64::consts::TAU * r / spacing).ceil() as usize).max(3);
            for i in 0..n {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                out.push(([self.x + r * a.cos(), self.y + r * a.sin(), self.z1], Face::Top));
            }
        }
    }
}

/// An axis-aligned ellipsoid.
#[derive(Clone, Debug)]
pub(crate) struct Ellipsoid {
    pub center: [f64; 3],
    pub radii: [f64; 3],
}

impl Ellipsoid {
    fn scaled(&self, p: [f64; 3]) -> [f64; 3] {
        [
            (p[0] - self.center[0]) / self.radii[0],
            (p[1] - self.center[1]) / self.radii[1],
            (p[2] - self.center[2]) / self.radii[2],
        ]
    }

    fn normal_at(&self, p: [f64; 3]) -> [f64; 3] {
        let g = [
            (p[0] - self.center[0]) / (self.radii[0] * self.radii[0]),
            (p[1] - self.center[1]) / (self.radii[1] * self.radii[1]),
            (p[2] - self.center[2]) / (self.radii[2] * self.radii[2]),
        ];
        let n = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt().max(1e-15);
        [g[0] / n, g[1] / n, g[2] / n]
    }

    fn intersect(&self, o: [f64; 3], d: [f64; 3]) -> Option<SolidHit> {
        let so = self.scaled(o);
        let sd = [d[0] / self.radii[0], d[1] / self.radii[1], d[2] / self.radii[2]];
        let a = sd[0] * sd[0] + sd[1] * sd[1] + sd[2] * sd[2];
        let b = so[0] * sd[0] + so[1] * sd[1] + so[2] * sd[2];
        let c = so[0] * so[0] + so[1] * so[1] + so[2] * so[2] - 1.0;
        let disc = b * b - a * c;
        if disc < 0.0 || c < 0.0 {
            return None;
        }
        let t = (-b - disc.sqrt()) / a;
        if t < T_MIN {
            return None;
        }
        let p = [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]];
        Some(SolidHit { t, normal: self.normal_at(p), face: Face::Side })
    }

    /// First-order distance estimate `k0 (k0 - 1) / k1`: exact on the surface,
    /// good within centimetres of it, which is all truth queries need.
    fn signed_distance(&self, p: [f64; 3]) -> f64 {
        let s = self.scaled(p);
        let k0 = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
        let s2 = [s[0] / self.radii[0], s[1] / self.radii[1], s[2] / self.radii[2]];
        let k1 = (s2[0] * s2[0] + s2[1] * s2[1] + s2[2] * s2[2]).sqrt();
        if k1 < 1e-15 {
            return -self.radii[0].min(self.radii[1]).min(self.radii[2]);
        }
        k0 * (k0 - 1.0) / k1
    }

    fn sample_surface(&self, spacing: f64, out: &mut Vec<([f64; 3], Face)>) {
        let r_mean = (self.radii[0] + self.radii[1] + self.radii[2]) / 3.0;
        let rings = ((std::f64::consts::PI * r_mean / spacing).ceil() as usize).max(2);
        for k in 0..rings {
            let lat = -std::f64::consts::FRAC_PI_2 + (k as f64 + 0.5) * std::f64::consts::PI / rings as f64;
            let ring = lat.cos() * self.radii[0].max(self.radii[1]);
            let n = ((std::f64::consts::TAU * ring / spacing).ceil() as usize).max(3);
            for i in 0..n {
                let lon = std::f64::consts::TAU * i as f64 / n as f64;
                let p = [
                    self.center[0] + self.radii[0] * lat.cos() * lon.cos(),
                    self.center[1] + self.radii[1] * lat.cos() * lon.sin(),
                    self.center[2] + self.radii[2] * lat.sin(),
                ];
                out.push((p, Face::Side));
            }
        }
    }
}

#[derive(Clone, Debug)]
pub(crate) enum Shape {
    Box(OrientedBox),
    Cylinder(Cylinder),
    Ellipsoid(Ellipsoid),
}

impl Shape {
    pub(crate) fn intersect(&self, o: [f64; 3], d: [f64; 3]) -> Option<SolidHit> {
        match self {
            Shape::Box(b) => b.intersect(o, d),
            Shape::Cylinder(c) => c.intersect(o, d),
            Shape::Ellipsoid(e) => e.intersect(o, d),
        }
    }

    /// Negative inside, zero on the surface, positive outside (m; approximate
    /// away from the surface for ellipsoids).
    pub(crate) fn signed_distance(&self, p: [f64; 3]) -> f64 {
        match self {
            Shape::Box(b) => b.signed_distance(p),
            Shape::Cylinder(c) => c.signed_distance(p),
            Shape::Ellipsoid(e) => e.signed_distance(p),
        }
    }

    /// The face nearest to `p` (a point on or near the surface).
    pub(crate) fn face_at(&self, p: [f64; 3]) -> Face {
        match self {
            Shape::Box(b) => b.face_at(p),
            Shape::Cylinder(c) => c.face_at(p),
            Shape::Ellipsoid(_) => Face::Side,
        }
    }

    /// Ground-plane bounding rectangle, for the culling grid.
    pub(crate) fn footprint_bounds(&self) -> ([f64; 2], [f64; 2]) {
        match self {
            Shape::Box(b) => b.footprint_bounds(),
            Shape::Cylinder(c) => ([c.x - c.radius, c.y - c.radius], [c.x + c.radius, c.y + c.radius]),
            Shape::Ellipsoid(e) => (
                [e.center[0] - e.radii[0], e.center[1] - e.radii[1]],
                [e.center[0] + e.radii[0], e.center[1] + e.radii[1]],
            ),
        }
    }

    /// Lowest and highest z of the solid.
    pub(crate) fn vertical_bounds(&self) -> (f64, f64) {
        match self {
            Shape::Box(b) => (b.center[2] - b.half[2], b.center[2] + b.half[2]),
            Shape::Cylinder(c) => (c.z0, c.z1),
            Shape::Ellipsoid(e) => (e.center[2] - e.radii[2], e.center[2] + e.radii[2]),
        }
    }

    /// Points covering the whole surface about `spacing` apart, with their faces.
    pub(crate) fn sample_surface(&self, spacing: f64) -> Vec<([f64; 3], Face)> {
        let mut out = Vec::new();
        match self {
            Shape::Box(b) => b.sample_surface(spacing, &mut out),
            Shape::Cylinder(c) => c.sample_surface(spacing, &mut out),
            Shape::Ellipsoid(e) => e.sample_surface(spacing, &mut out),
        }
        out
    }
}

/// One solid of the scene with what it is made of.
#[derive(Clone, Debug)]
pub(crate) struct Primitive {
    pub shape: Shape,
    pub class: u32,
    /// A raised walkable slab (sidewalk, curb, stair tread, porch): its top is
    /// ground, and its edges are steps.
    pub slab: bool,
    /// Per-object appearance seed (paint colour, facade tint, ...).
    pub style: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shapes() -> Vec<Shape> {
        vec![
            Shape::Box(OrientedBox::new([1.0, 2.0, 0.5], [1.0, 0.5, 0.5], 0.4)),
            Shape::Cylinder(Cylinder { x: -1.0, y: 0.5, radius: 0.3, z0: -0.5, z1: 3.0 }),
            Shape::Ellipsoid(Ellipsoid { center: [0.0, -2.0, 1.0], radii: [1.5, 1.0, 0.8] }),
        ]
    }

    #[test]
    fn ray_hits_lie_on_the_surface_and_samples_too() {
        for shape in shapes() {
            let (lo, hi) = shape.footprint_bounds();
            let target = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, 0.6];
            let mut hits = 0;
            for k in 0..50 {
                let a = k as f64 * 0.37;
                let o = [target[0] + 8.0 * a.cos(), target[1] + 8.0 * a.sin(), 1.0 + (k % 5) as f64];
                let mut d = [target[0] - o[0] + 0.05 * (k % 3) as f64, target[1] - o[1], target[2] - o[2]];
                let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                d = [d[0] / n, d[1] / n, d[2] / n];
                if let Some(hit) = shape.intersect(o, d) {
                    hits += 1;
                    let p = [o[0] + hit.t * d[0], o[1] + hit.t * d[1], o[2] + hit.t * d[2]];
                    assert!(shape.signed_distance(p).abs() < 1e-9, "{shape:?} {p:?}");
                    let dot = hit.normal[0] * d[0] + hit.normal[1] * d[1] + hit.normal[2] * d[2];
                    assert!(dot < 0.0, "normal faces the ray");
                    assert_eq!(shape.face_at(p), hit.face);
                }
            }
            assert!(hits > 40, "{shape:?}: {hits}");
            for (p, _) in shape.sample_surface(0.1) {
                assert!(shape.signed_distance(p).abs() < 1e-9, "{shape:?} sample {p:?}");
            }
        }
    }

    #[test]
    fn box_footprint_and_edges() {
        let b = OrientedBox::new([0.0, 0.0, 0.0], [2.0, 1.0, 0.5], std::f64::consts::FRAC_PI_2);
        assert!(b.footprint_contains(0.9, 1.9) && !b.footprint_contains(1.9, 0.9));
        let edges = b.nearest_edge_points(0.0, 1.5);
        let nearest =
            edges.iter().map(|(p, _)| ((p[0]).powi(2) + (p[1] - 1.5).powi(2)).sqrt()).fold(f64::INFINITY, f64::min);
        assert!((nearest - 0.5).abs() < 1e-12);
    }
}
