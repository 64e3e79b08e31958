//! Rigid transforms between the sensor frame and the map frame.

use serde::{Deserialize, Serialize};

/// A 3×4 row-major `[R | t]` transform in double precision.
///
/// Points are transformed in `f64` and rounded to `f32` once, the frame
/// convention of the original pipeline (PCL `transformPointCloud` with a
/// double matrix).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    pub m: [[f64; 4]; 3],
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    pub const IDENTITY: Transform = Transform { m: [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]] };

    /// From 12 row-major values (the KITTI `poses.txt` / `calib.txt` layout).
    pub fn from_row_major(v: &[f64; 12]) -> Self {
        Transform { m: [[v[0], v[1], v[2], v[3]], [v[4], v[5], v[6], v[7]], [v[8], v[9], v[10], v[11]]] }
    }

    pub fn from_translation(t: [f64; 3]) -> Self {
        let mut out = Self::IDENTITY;
        for (row, ti) in out.m.iter_mut().zip(t) {
            row[3] = ti;
        }
        out
    }

    /// From a translation and a unit quaternion `(x, y, z, w)`; the quaternion is normalised.
    pub fn from_translation_quaternion(t: [f64; 3], q: [f64; 4]) -> Self {
        let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
        let (x, y, z, w) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
        Transform {
            m: [
                [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w), t[0]],
                [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w), t[1]],
                [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y), t[2]],
            ],
        }
    }

    /// `self · other` (apply `other` first).
    pub fn compose(&self, other: &Transform) -> Transform {
        let a = &self.m;
        let b = &other.m;
        let mut m = [[0.0; 4]; 3];
        for (i, row) in m.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
            }
            row[3] += a[i][3];
        }
        Transform { m }
    }

    /// The inverse of a rigid transform (rotation part assumed orthonormal).
    pub fn inverse(&self) -> Transform {
        let r = &self.m;
        let mut m = [[0.0; 4]; 3];
        for (i, row) in m.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().take(3).enumerate() {
                *v = r[j][i];
            }
            row[3] = -(r[0][i] * r[0][3] + r[1][i] * r[1][3] + r[2][i] * r[2][3]);
        }
        Transform { m }
    }

    /// The unit quaternion `(x, y, z, w)` of the rotation (orthonormal rotation assumed).
    pub fn quaternion(&self) -> [f64; 4] {
        let m = &self.m;
        let half_root = |v: f64| v.max(0.0).sqrt() / 2.0;
        let w = half_root(1.0 + m[0][0] + m[1][1] + m[2][2]);
        let x = half_root(1.0 + m[0][0] - m[1][1] - m[2][2]);
        let y = half_root(1.0 - m[0][0] + m[1][1] - m[2][2]);
        let z = half_root(1.0 - m[0][0] - m[1][1] + m[2][2]);
        let signed = |v: f64, s: f64| if s < 0.0 { -v } else { v };
        [signed(x, m[2][1] - m[1][2]), signed(y, m[0][2] - m[2][0]), signed(z, m[1][0] - m[0][1]), w]
    }

    /// The angle (radians) of the rotation between `self` and `other`: trace(Rᵀ R') = 1 + 2 cos θ.
    pub fn rotation_angle_to(&self, other: &Transform) -> f64 {
        let trace: f64 = (0..3).map(|i| (0..3).map(|k| self.m[k][i] * other.m[k][i]).sum::<f64>()).sum();
        ((trace - 1.0) / 2.0).clamp(-1.0, 1.0).acos()
    }

    pub fn translation(&self) -> [f64; 3] {
        [self.m[0][3], self.m[1][3], self.m[2][3]]
    }

    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let m = &self.m;
        [
            m[0][0] * p[0] + m[0][1] * p[1] + m[0][2] * p[2] + m[0][3],
            m[1][0] * p[0] + m[1][1] * p[1] + m[1][2] * p[2] + m[1][3],
            m[2][0] * p[0] + m[2][1] * p[1] + m[2][2] * p[2] + m[2][3],
        ]
    }

    /// Transform an `f32` point in double precision and round the result to `f32`.
    pub fn apply_f32(&self, p: [f32; 3]) -> [f32; 3] {
        let q = self.apply([p[0] as f64, p[1] as f64, p[2] as f64]);
        [q[0] as f32, q[1] as f32, q[2] as f32]
    }

    pub fn is_identity(&self) -> bool {
        *self == Self::IDENTITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compose_with_inverse_is_identity() {
        let t = Transform::from_translation_quaternion([1.0, -2.0, 3.0], [0.1, 0.2, 0.3, 0.9]);
        let id = t.compose(&t.inverse());
        for i in 0..3 {
            for j in 0..4 {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((id.m[i][j] - want).abs() < 1e-12, "{i},{j}: {}", id.m[i][j]);
            }
        }
    }

    #[test]
    fn quaternion_round_trips_and_angles() {
        for q in [[0.0, 0.0, 0.0, 1.0], [0.1, -0.7, 0.3, 0.6], [0.5, 0.5, -0.5, 0.5]] {
            let t = Transform::from_translation_quaternion([1.0, 2.0, 3.0], q);
            let back = Transform::from_translation_quaternion([1.0, 2.0, 3.0], t.quaternion());
            for (a, b) in t.m.iter().flatten().zip(back.m.iter().flatten()) {
                assert!((a - b).abs() < 1e-9, "{q:?}");
            }
        }
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let quarter = Transform::from_translation_quaternion([5.0, 0.0, 0.0], [0.0, 0.0, h, h]);
        assert!((Transform::IDENTITY.rotation_angle_to(&quarter) - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        assert_eq!(quarter.rotation_angle_to(&quarter), 0.0);
    }

    #[test]
    fn quaternion_rotates_x_to_y_for_90_degrees_about_z() {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let t = Transform::from_translation_quaternion([0.0; 3], [0.0, 0.0, h, h]);
        let p = t.apply([1.0, 0.0, 0.0]);
        assert!((p[0]).abs() < 1e-12 && (p[1] - 1.0).abs() < 1e-12);
    }
}
