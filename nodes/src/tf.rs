//! A TF listener: the frame tree from `/tf` and `/tf_static`, looked up at a
//! time with interpolation between samples, waiting for data up to a timeout.
//!
//! Frame ids are compared without a leading `/` (`/map` and `map` are the same
//! frame, as in tf2). Dynamic edges keep [`HISTORY_NS`] of samples.

use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use mlmap_core::Transform;
use nalgebra::{Quaternion, UnitQuaternion, Vector4};
use thiserror::Error;

use crate::msg::geometry_msgs::TransformStamped;
use crate::msg::tf2_msgs::TFMessage;

/// How much history a dynamic edge keeps (nanoseconds of message time).
pub const HISTORY_NS: i64 = 30_000_000_000;

#[derive(Debug, Error, PartialEq)]
pub enum TfError {
    #[error("frame `{0}` is unknown to TF")]
    UnknownFrame(String),
    #[error("frames `{0}` and `{1}` are not connected in the TF tree")]
    NotConnected(String, String),
    #[error("no transform {parent} → {child} at {time:.3} s (samples from {first:.3} s to {last:.3} s)")]
    Extrapolation { parent: String, child: String, time: f64, first: f64, last: f64 },
    #[error("transform {parent} → {child} ignored: {reason}")]
    Invalid { parent: String, child: String, reason: String },
}

/// How far |q|² may be from 1 (tf2's tolerance for a denormalised quaternion).
const QUATERNION_TOLERANCE: f64 = 0.01;

/// Why a transform cannot be a rigid motion, if it cannot.
fn invalid(t: [f64; 3], q: [f64; 4]) -> Option<String> {
    if t.iter().chain(&q).any(|v| !v.is_finite()) {
        return Some(format!("not finite (translation {t:?}, rotation {q:?})"));
    }
    let n2 = q.iter().map(|v| v * v).sum::<f64>();
    ((n2 - 1.0).abs() > QUATERNION_TOLERANCE).then(|| {
        format!("the rotation ({}, {}, {}, {}) is not a unit quaternion (|q|² = {n2})", q[0], q[1], q[2], q[3])
    })
}

/// One edge sample: parent ← child as translation and unit quaternion (x, y, z, w).
#[derive(Clone, Copy, Debug)]
struct Sample {
    stamp: i64,
    t: [f64; 3],
    q: [f64; 4],
}

#[derive(Debug)]
struct Edge {
    parent: String,
    is_static: bool,
    samples: VecDeque<Sample>,
}

/// The frame tree, child → parent edge.
#[derive(Debug, Default)]
pub struct TfTree {
    edges: HashMap<String, Edge>,
}

pub fn frame_name(id: &str) -> &str {
    id.trim_start_matches('/')
}

pub fn stamp_ns(t: rosrust::Time) -> i64 {
    t.sec as i64 * 1_000_000_000 + t.nsec as i64
}

fn secs(ns: i64) -> f64 {
    ns as f64 * 1e-9
}

impl TfTree {
    /// Adds a sample; one that is no rigid motion (NaN, a zero or scaled
    /// quaternion) is refused, as tf2 does, so it cannot empty a scan.
    pub fn add(&mut self, tf: &TransformStamped, is_static: bool) -> Result<(), TfError> {
        let child = frame_name(&tf.child_frame_id).to_string();
        let (tr, r) = (&tf.transform.translation, &tf.transform.rotation);
        let sample = Sample { stamp: stamp_ns(tf.header.stamp), t: [tr.x, tr.y, tr.z], q: [r.x, r.y, r.z, r.w] };
        let parent = frame_name(&tf.header.frame_id).to_string();
        if let Some(reason) = invalid(sample.t, sample.q) {
            return Err(TfError::Invalid { parent, child, reason });
        }
        let edge = self.edges.entry(child).or_insert_with(|| Edge {
            parent: parent.clone(),
            is_static,
            samples: VecDeque::new(),
        });
        edge.parent = parent;
        edge.is_static = is_static;
        if is_static {
            edge.samples.clear();
            edge.samples.push_back(sample);
            return Ok(());
        }
        // Samples stay sorted by stamp; a jump back in time (a replayed bag) starts over.
        if edge.samples.back().is_some_and(|s| s.stamp > sample.stamp + HISTORY_NS) {
            edge.samples.clear();
        }
        let at = edge.samples.partition_point(|s| s.stamp <= sample.stamp);
        edge.samples.insert(at, sample);
        let newest = edge.samples.back().map_or(sample.stamp, |s| s.stamp);
        while edge.samples.front().is_some_and(|s| s.stamp < newest - HISTORY_NS) {
            edge.samples.pop_front();
        }
        Ok(())
    }

    /// Frames from `frame` up to the root, with the edges' parents.
    fn chain<'a>(&'a self, frame: &'a str) -> Vec<&'a str> {
        let mut out = vec![frame];
        let mut f = frame;
        while let Some(e) = self.edges.get(f) {
            if out.contains(&e.parent.as_str()) {
                break; // a cycle in bad input; stop rather than loop
            }
            f = &e.parent;
            out.push(f);
        }
        out
    }

    /// The edge `parent ← child` at `time`. With a `tolerance`, a sample at most
    /// that far from `time` is taken as it is (the nearest one) instead of
    /// interpolating; with `outside`, also when `time` lies outside the samples.
    fn edge_at(&self, child: &str, time: i64, tolerance: i64, outside: bool) -> Result<Transform, TfError> {
        let e = &self.edges[child];
        let (first, last) = (e.samples.front().unwrap(), e.samples.back().unwrap());
        let near = |s: &Sample| (s.stamp - time).abs() <= tolerance;
        let s = if e.is_static || time == 0 {
            *last
        } else if time < first.stamp || time > last.stamp {
            let nearest = if time < first.stamp { first } else { last };
            if !(outside && near(nearest)) {
                return Err(TfError::Extrapolation {
                    parent: e.parent.clone(),
                    child: child.to_string(),
                    time: secs(time),
                    first: secs(first.stamp),
                    last: secs(last.stamp),
                });
            }
            *nearest
        } else {
            let i = e.samples.partition_point(|s| s.stamp < time);
            let b = e.samples[i];
            if b.stamp == time || i == 0 {
                b
            } else {
                let a = e.samples[i - 1];
                let nearest = if time - a.stamp <= b.stamp - time { a } else { b };
                if near(&nearest) {
                    nearest
                } else {
                    interpolate(&a, &b, time)
                }
            }
        };
        Ok(Transform::from_translation_quaternion(s.t, s.q))
    }

    /// `target ← source` at `time` (0 = the latest of every edge); see
    /// [`TfTree::edge_at`] for `tolerance` (ns) and `outside`.
    pub fn lookup(
        &self,
        target: &str,
        source: &str,
        time: i64,
        tolerance: i64,
        outside: bool,
    ) -> Result<Transform, TfError> {
        let (target, source) = (frame_name(target), frame_name(source));
        if target == source {
            return Ok(Transform::default());
        }
        for f in [target, source] {
            if !self.edges.contains_key(f) && !self.edges.values().any(|e| e.parent == f) {
                return Err(TfError::UnknownFrame(f.to_string()));
            }
        }
        let (up_s, up_t) = (self.chain(source), self.chain(target));
        let common = up_s
            .iter()
            .position(|f| up_t.contains(f))
            .ok_or_else(|| TfError::NotConnected(target.into(), source.into()))?;
        let root = up_s[common];
        // root ← source and root ← target, composed along each chain.
        let to_root = |chain: &[&str]| -> Result<Transform, TfError> {
            let mut t = Transform::default();
            for f in chain.iter().take_while(|f| **f != root) {
                t = self.edge_at(f, time, tolerance, outside)?.compose(&t);
            }
            Ok(t)
        };
        let root_source = to_root(&up_s)?;
        let root_target = to_root(&up_t)?;
        Ok(root_target.inverse().compose(&root_source))
    }
}

fn interpolate(a: &Sample, b: &Sample, time: i64) -> Sample {
    let w = (time - a.stamp) as f64 / (b.stamp - a.stamp) as f64;
    let t = [0, 1, 2].map(|i| a.t[i] + w * (b.t[i] - a.t[i]));
    let unit = |q: [f64; 4]| UnitQuaternion::from_quaternion(Quaternion::from(Vector4::from(q)));
    let (qa, qb) = (unit(a.q), unit(b.q));
    // Slerp turns at a constant rate (tf2's rule), on the short arc as q and −q
    // are the same rotation; it gives up only where the two orientations
    // coincide to rounding, and then either sample's will do.
    let q = qa.try_slerp(&qb, w, f64::EPSILON).unwrap_or(qa);
    Sample { stamp: time, t, q: q.coords.into() }
}

/// A TF listener subscribed to `/tf` and `/tf_static`.
#[derive(Clone)]
pub struct TfListener {
    tree: Arc<(Mutex<TfTree>, Condvar)>,
    _subscribers: Arc<Vec<rosrust::Subscriber>>,
}

impl TfListener {
    pub fn new() -> anyhow::Result<Self> {
        let tree: Arc<(Mutex<TfTree>, Condvar)> = Arc::default();
        let subscribe = |topic: &str, is_static: bool| {
            let tree = tree.clone();
            rosrust::subscribe(topic, 100, move |m: TFMessage| {
                let (lock, cv) = &*tree;
                let mut t = lock.lock().expect("tf lock");
                for tf in &m.transforms {
                    if let Err(e) = t.add(tf, is_static) {
                        rosrust::ros_err!("{e}");
                    }
                }
                cv.notify_all();
            })
            .map_err(|e| anyhow::anyhow!("cannot subscribe to {topic}: {e}"))
        };
        let subs = vec![subscribe("/tf", false)?, subscribe("/tf_static", true)?];
        Ok(TfListener { tree, _subscribers: Arc::new(subs) })
    }

    /// `target ← source` at `time`, waiting up to `timeout` for the data to
    /// arrive. A sample within `tolerance` of `time` is taken as it is (poses
    /// that jump, such as a simulator's, must not be interpolated); one outside
    /// the samples only after the wait.
    pub fn lookup(
        &self,
        target: &str,
        source: &str,
        time: i64,
        timeout: Duration,
        tolerance: Duration,
    ) -> Result<Transform, TfError> {
        let deadline = Instant::now() + timeout;
        let (lock, cv) = &*self.tree;
        let mut tree = lock.lock().expect("tf lock");
        loop {
            let tol = tolerance.as_nanos() as i64;
            let result = tree.lookup(target, source, time, tol, false);
            let now = Instant::now();
            let retry = match &result {
                Ok(_) => false,
                // Too old data never comes back; everything else may still arrive.
                Err(TfError::Extrapolation { time, first, .. }) => time >= first || !tolerance.is_zero(),
                Err(_) => true,
            };
            if !retry || now >= deadline {
                return result.or_else(|e| match e {
                    TfError::Extrapolation { .. } => tree.lookup(target, source, time, tol, true),
                    other => Err(other),
                });
            }
            tree = cv.wait_timeout(tree, deadline - now).expect("tf lock").0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tf(parent: &str, child: &str, sec: u32, t: [f64; 3], q: [f64; 4]) -> TransformStamped {
        let mut m = TransformStamped::default();
        m.header.frame_id = parent.into();
        m.header.stamp = rosrust::Time { sec, nsec: 0 };
        m.child_frame_id = child.into();
        m.transform.translation.x = t[0];
        m.transform.translation.y = t[1];
        m.transform.translation.z = t[2];
        (m.transform.rotation.x, m.transform.rotation.y, m.transform.rotation.z, m.transform.rotation.w) =
            (q[0], q[1], q[2], q[3]);
        m
    }

    const ID: [f64; 4] = [0.0, 0.0, 0.0, 1.0];

    #[test]
    fn chains_interpolation_and_errors() {
        let mut tree = TfTree::default();
        tree.add(&tf("/map", "odom", 0, [1.0, 0.0, 0.0], ID), true).unwrap();
        tree.add(&tf("odom", "base", 10, [0.0, 0.0, 0.0], ID), false).unwrap();
        tree.add(&tf("odom", "base", 20, [2.0, 4.0, 0.0], ID), false).unwrap();
        let h = std::f64::consts::FRAC_1_SQRT_2;
        tree.add(&tf("base", "lidar", 0, [0.0, 0.0, 1.0], [0.0, 0.0, h, h]), true).unwrap();

        let t = tree.lookup("map", "lidar", 15_000_000_000, 0, false).unwrap();
        let p = t.apply([1.0, 0.0, 0.0]); // rotated 90° about z: x → y
        let want = [1.0 + 1.0, 2.0 + 1.0, 1.0];
        for i in 0..3 {
            assert!((p[i] - want[i]).abs() < 1e-9, "{p:?}");
        }
        let back = tree.lookup("lidar", "map", 15_000_000_000, 0, false).unwrap().apply(p);
        assert!((back[0] - 1.0).abs() < 1e-9 && back[1].abs() < 1e-9 && back[2].abs() < 1e-9);

        assert!(matches!(tree.lookup("map", "base", 25_000_000_000, 0, false), Err(TfError::Extrapolation { .. })));
        assert_eq!(tree.lookup("map", "camera", 0, 0, false), Err(TfError::UnknownFrame("camera".into())));
        tree.add(&tf("world", "other", 0, [0.0; 3], ID), true).unwrap();
        assert!(matches!(tree.lookup("map", "other", 0, 0, false), Err(TfError::NotConnected(..))));
        assert_eq!(tree.lookup("map", "lidar", 0, 0, false).unwrap().translation(), [3.0, 4.0, 1.0]);
        // Within the tolerance, the nearest sample.
        let ms = 1_000_000;
        assert!(tree.lookup("map", "base", 9_950 * ms, 100 * ms, false).is_err());
        assert_eq!(tree.lookup("map", "base", 9_950 * ms, 100 * ms, true).unwrap().translation(), [1.0, 0.0, 0.0]);
        // Inside the samples: the nearest within the tolerance, else interpolated.
        assert_eq!(tree.lookup("map", "base", 19_950 * ms, 100 * ms, false).unwrap().translation(), [3.0, 4.0, 0.0]);
        assert_eq!(tree.lookup("map", "base", 15_000 * ms, 100 * ms, false).unwrap().translation(), [2.0, 2.0, 0.0]);
    }

    #[test]
    fn transforms_that_are_no_rigid_motion_are_refused_naming_the_frames() {
        let mut tree = TfTree::default();
        for (q, what) in [
            ([0.0; 4], "not a unit quaternion"),
            ([0.0, 0.0, 0.0, 2.0], "|q|² = 4"),
            ([f64::NAN, 0.0, 0.0, 1.0], "not finite"),
        ] {
            let e = tree.add(&tf("map", "lidar", 0, [0.0; 3], q), false).unwrap_err().to_string();
            assert!(e.contains("map → lidar") && e.contains(what), "{e}");
        }
        let e = tree.add(&tf("map", "lidar", 0, [f64::INFINITY, 0.0, 0.0], ID), true).unwrap_err().to_string();
        assert!(e.contains("not finite"), "{e}");
        assert!(tree.lookup("map", "lidar", 0, 0, false).is_err(), "a refused transform is not in the tree");
        // Within tf2's tolerance, a quaternion is taken (and normalised).
        tree.add(&tf("map", "lidar", 0, [0.0; 3], [0.0, 0.0, 0.0, 1.004]), true).unwrap();
        assert!(tree.lookup("map", "lidar", 0, 0, false).unwrap().is_identity());
    }

    /// Between 0° and 90° about z, the rotation turns at a constant rate:
    /// 45° half-way and 22.5° a quarter of the way (a normalised lerp gives 21.6°).
    #[test]
    fn interpolation_is_slerp() {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let mut tree = TfTree::default();
        tree.add(&tf("odom", "base", 10, [0.0; 3], ID), false).unwrap();
        tree.add(&tf("odom", "base", 14, [0.0; 3], [0.0, 0.0, h, h]), false).unwrap();
        let ms = 1_000_000;
        for (at, degrees) in [(12_000 * ms, 45.0f64), (11_000 * ms, 22.5)] {
            let t = tree.lookup("odom", "base", at, 0, false).unwrap();
            let angle = Transform::IDENTITY.rotation_angle_to(&t);
            assert!((angle - degrees.to_radians()).abs() < 1e-12, "{} vs {degrees}", angle.to_degrees());
            let p = t.apply([1.0, 0.0, 0.0]);
            let (c, s) = (degrees.to_radians().cos(), degrees.to_radians().sin());
            assert!((p[0] - c).abs() < 1e-12 && (p[1] - s).abs() < 1e-12 && p[2].abs() < 1e-12, "{p:?}");
        }
        // The same rotation written as −q: the short arc, not a full turn round.
        let a = Sample { stamp: 0, t: [0.0; 3], q: [0.0, 0.0, h, h] };
        let b = Sample { stamp: 2, t: [0.0; 3], q: [0.0, 0.0, -h, -h] };
        let mid = interpolate(&a, &b, 1);
        let q = Transform::from_translation_quaternion([0.0; 3], mid.q);
        let quarter = Transform::from_translation_quaternion([0.0; 3], a.q);
        assert!(quarter.rotation_angle_to(&q) < 1e-7, "{:?}", mid.q);
    }
}
