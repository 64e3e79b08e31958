//! Seeded dead-reckoning drift: the "estimated poses" of the labelling table.

use nalgebra::Rotation3;

#[allow(unused_imports)]
use super::*;

/// Seeded odometry drift that turns exact poses into "estimated" ones.
///
/// For every step `k-1 → k` of length `d` (m) the relative motion
/// `T_{k-1}⁻¹ T_k` is multiplied by an error transform with independent
/// Gaussian components: translation `N(0, (translation_per_m · d)²)` on each
/// axis, yaw `N(0, (yaw_per_m · d)²)`, roll and pitch `N(0, (tilt_per_m · d)²)`;
/// the estimate is the chain of the noisy relative motions from the exact
/// first pose. The defaults (1 % of the distance, 0.002 rad/m yaw,
/// 0.0005 rad/m roll/pitch) are those of a decent wheel/LiDAR odometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriftModel {
    pub seed: u64,
    pub translation_per_m: f64,
    pub yaw_per_m: f64,
    pub tilt_per_m: f64,
}

impl Default for DriftModel {
    fn default() -> Self {
        DriftModel { seed: 1, translation_per_m: 0.01, yaw_per_m: 0.002, tilt_per_m: 0.0005 }
    }
}

/// A standard normal draw for `(seed, stream, frame)` (Box–Muller on the core's hash RNG).
pub(super) fn normal(seed: u64, stream: u64, frame: u64) -> f64 {
    let u1 = mlmap_core::rng::uniform(seed, stream, frame, 0).max(1e-300);
    let u2 = mlmap_core::rng::uniform(seed, stream, frame, 1);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// `[R | t]` with `R = Rz(yaw) · Ry(pitch) · Rx(roll)`.
pub(super) fn rigid(t: [f64; 3], roll: f64, pitch: f64, yaw: f64) -> Transform {
    Transform::new(*Rotation3::from_euler_angles(roll, pitch, yaw).matrix(), t.into())
}

/// The exact poses corrupted by the drift model (see [`DriftModel`]); the first pose stays exact.
pub fn estimated_poses(exact: &[Transform], model: &DriftModel) -> Vec<Transform> {
    let mut out: Vec<Transform> = Vec::with_capacity(exact.len());
    for (k, pose) in exact.iter().enumerate() {
        if k == 0 {
            out.push(*pose);
            continue;
        }
        let relative = exact[k - 1].inverse().compose(pose);
        let d = {
            let t = relative.translation();
            (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt()
        };
        let g = |stream: u64| normal(model.seed, stream, k as u64);
        let st = model.translation_per_m * d;
        let error = rigid(
            [g(1) * st, g(2) * st, g(3) * st],
            g(4) * model.tilt_per_m * d,
            g(5) * model.tilt_per_m * d,
            g(6) * model.yaw_per_m * d,
        );
        let previous = out[k - 1];
        out.push(previous.compose(&relative.compose(&error)));
    }
    out
}

pub(super) fn distance(a: &Transform, b: &Transform) -> f64 {
    let (p, q) = (a.translation(), b.translation());
    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
}
