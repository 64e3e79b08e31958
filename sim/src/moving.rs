//! Objects that move during the run: what a moving object is at one frame
//! ([`MovingObject`], public: the per-frame truth) and how a planned object
//! follows its path ([`Mover`]). Where the paths go is decided in `traffic.rs`.
//!
//! Time is `frame × moving.frame_interval_s`; an object moves at constant speed
//! along a ground-plane polyline, standing on the walkable ground under its
//! centre, and faces along the segment it is on.

use super::classes::class;
use super::primitives::OrientedBox;
use super::scene::Scene;

/// What kind of thing moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MovingKind {
    /// A 4.2 × 1.8 × 1.5 m box, 0.15 m above the road.
    Car,
    /// A 0.5 × 0.5 × 1.75 m box standing on the ground.
    Pedestrian,
}

impl MovingKind {
    /// Half extents along the heading, across it and up (m).
    pub(crate) fn half_extents(self) -> [f64; 3] {
        match self {
            MovingKind::Car => [2.1, 0.9, 0.75],
            MovingKind::Pedestrian => [0.25, 0.25, 0.875],
        }
    }

    /// Gap between the ground and the bottom of the box (m).
    fn clearance(self) -> f64 {
        match self {
            MovingKind::Car => 0.15,
            MovingKind::Pedestrian => 0.0,
        }
    }

    /// The class of its returns. The label set has no person class, so
    /// pedestrians are `car` too: the one class of things that are not there
    /// for good.
    pub fn class(self) -> u32 {
        class::CAR
    }
}

/// How far outside its box a point still counts as on a moving object (m):
/// ray hits computed in floating point land a little to either side.
pub const ON_SURFACE: f64 = 1e-6;

/// A moving object at one frame: a box turned about the vertical.
#[derive(Clone, Debug)]
pub struct MovingObject {
    pub kind: MovingKind,
    /// Its index in the world's list of moving objects, the same in every frame.
    pub id: usize,
    pub(crate) shape: OrientedBox,
    yaw: f64,
}

impl MovingObject {
    pub fn class(&self) -> u32 {
        self.kind.class()
    }

    /// Centre of the box in the world (m).
    pub fn center(&self) -> [f64; 3] {
        self.shape.center
    }

    /// Half extents along the heading, across it and up (m).
    pub fn half_extents(&self) -> [f64; 3] {
        self.shape.half
    }

    /// Heading: the angle of the box's long axis from x (rad).
    pub fn yaw(&self) -> f64 {
        self.yaw
    }

    /// Whether `p` is inside the box or on its surface (within [`ON_SURFACE`],
    /// so that the returns on it count).
    pub fn contains(&self, p: [f64; 3]) -> bool {
        let q = self.shape.to_local(p);
        (0..3).all(|a| q[a].abs() <= self.shape.half[a] + ON_SURFACE)
    }

    /// The axis-aligned bounding box `(lo, hi)`.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let (lo, hi) = self.shape.footprint_bounds();
        let (c, h) = (self.shape.center[2], self.shape.half[2]);
        ([lo[0], lo[1], c - h], [hi[0], hi[1], c + h])
    }

    /// Whether the box and the axis-aligned box `[lo, hi]` (a map cell, say)
    /// share interior: touching faces are not an overlap.
    pub fn overlaps_box(&self, lo: [f64; 3], hi: [f64; 3]) -> bool {
        let (blo, bhi) = self.bounds();
        if !(0..3).all(|a| blo[a] < hi[a] && bhi[a] > lo[a]) {
            return false;
        }
        // Separating axes left: the box's own two horizontal axes.
        let corners = [[lo[0], lo[1]], [hi[0], lo[1]], [lo[0], hi[1]], [hi[0], hi[1]]]
            .map(|[x, y]| self.shape.to_local([x, y, self.shape.center[2]]));
        (0..2).all(|a| {
            let (min, max) =
                corners.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(m, n), q| (m.min(q[a]), n.max(q[a])));
            min < self.shape.half[a] && max > -self.shape.half[a]
        })
    }
}

/// A ground-plane polyline walked by arc length; before its start and past its
/// end it goes on along its first and last segment.
#[derive(Clone, Debug)]
pub(crate) struct Path {
    points: Vec<[f64; 2]>,
    lengths: Vec<f64>,
}

impl Path {
    /// # Panics
    /// With fewer than two points or a zero-length segment.
    pub(crate) fn new(points: Vec<[f64; 2]>) -> Self {
        assert!(points.len() >= 2, "a path needs two points");
        let mut lengths = vec![0.0];
        for w in points.windows(2) {
            let l = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            assert!(l > 0.0, "a path segment has no length");
            lengths.push(lengths[lengths.len() - 1] + l);
        }
        Path { points, lengths }
    }

    /// Arc length of point `k`.
    pub(crate) fn length_at(&self, k: usize) -> f64 {
        self.lengths[k]
    }

    /// The position at arc length `s` and the heading there (rad).
    pub(crate) fn at(&self, s: f64) -> ([f64; 2], f64) {
        let last = self.points.len() - 2;
        let k = self.lengths.partition_point(|&l| l <= s).saturating_sub(1).min(last);
        let (a, b) = (self.points[k], self.points[k + 1]);
        let w = (s - self.lengths[k]) / (self.lengths[k + 1] - self.lengths[k]);
        ([a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])], (b[1] - a[1]).atan2(b[0] - a[0]))
    }
}

/// A planned moving object: its path, speed and where on the path it is at time 0.
#[derive(Clone, Debug)]
pub(crate) struct Mover {
    pub kind: MovingKind,
    pub path: Path,
    /// m/s along the path.
    pub speed: f64,
    /// Arc length at time 0.
    pub start: f64,
}

impl Mover {
    /// Footprint centre and heading at time `t` (s).
    pub(crate) fn ground_pose(&self, t: f64) -> ([f64; 2], f64) {
        self.path.at(self.start + self.speed * t)
    }

    /// The box at time `t`, standing on the walkable ground under its centre.
    pub(crate) fn at(&self, t: f64, scene: &Scene, id: usize) -> MovingObject {
        let ([x, y], yaw) = self.ground_pose(t);
        let half = self.kind.half_extents();
        let z = scene.ground_height(x, y) + self.kind.clearance() + half[2];
        MovingObject { kind: self.kind, id, shape: OrientedBox::new([x, y, z], half, yaw), yaw }
    }

    /// The axis-aligned footprint `(lo, hi)` at time `t`, ignoring the ground.
    pub(crate) fn footprint_at(&self, t: f64) -> ([f64; 2], [f64; 2]) {
        let (c, yaw) = self.ground_pose(t);
        OrientedBox::new([c[0], c[1], 0.0], self.kind.half_extents(), yaw).footprint_bounds()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn object(center: [f64; 3], yaw: f64) -> MovingObject {
        let half = MovingKind::Car.half_extents();
        MovingObject { kind: MovingKind::Car, id: 0, shape: OrientedBox::new(center, half, yaw), yaw }
    }

    #[test]
    fn a_path_is_walked_by_arc_length_and_extended_past_its_ends() {
        let path = Path::new(vec![[0.0, 0.0], [2.0, 0.0], [2.0, 3.0]]);
        assert_eq!(path.at(1.0), ([1.0, 0.0], 0.0));
        let (p, heading) = path.at(4.0);
        assert!((p[0] - 2.0).abs() < 1e-12 && (p[1] - 2.0).abs() < 1e-12);
        assert!((heading - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(path.at(-1.0).0, [-1.0, 0.0]);
        let (far, _) = path.at(10.0);
        assert!((far[1] - 8.0).abs() < 1e-12);
    }

    #[test]
    fn containment_and_cell_overlap_follow_the_turned_box() {
        let turned = object([0.0, 0.0, 1.0], std::f64::consts::FRAC_PI_4);
        assert!(turned.contains([1.4, 1.4, 1.0]) && !turned.contains([1.4, -1.4, 1.0]));
        // This cell lies inside the bounding box but off the turned footprint.
        assert!(!turned.overlaps_box([1.3, -1.6, 0.9], [1.4, -1.5, 1.0]));
        assert!(turned.overlaps_box([1.3, 1.3, 0.9], [1.4, 1.4, 1.0]));
        // Touching the top face is not overlapping it.
        let straight = object([0.0, 0.0, 1.0], 0.0);
        assert!(!straight.overlaps_box([0.0, 0.0, 1.75], [0.1, 0.1, 1.85]));
        assert!(straight.overlaps_box([2.0, 0.8, 1.7], [2.2, 1.0, 1.8]));
        let (lo, hi) = straight.bounds();
        assert_eq!((lo, hi), ([-2.1, -0.9, 0.25], [2.1, 0.9, 1.75]));
    }
}
