//! Rigid transforms between the sensor frame and the map frame.

use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// A 3×4 `[R | t]` transform in double precision.
///
/// Points are transformed in `f64` and rounded to `f32` once, the frame
/// convention of the original pipeline (PCL `transformPointCloud` with a
/// double matrix). `R` is kept as a plain matrix, not a unit quaternion:
/// KITTI's poses are orthonormal only to the precision of the file, and maps
/// must not change with a round trip through a quaternion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "Rows", into = "Rows")]
pub struct Transform {
    rotation: Matrix3<f64>,
    translation: Vector3<f64>,
}

/// The serialised form: `{"m": [[r00, r01, r02, t0], ...]}`, as before nalgebra.
#[derive(Serialize, Deserialize)]
struct Rows {
    m: [[f64; 4]; 3],
}

impl From<Rows> for Transform {
    fn from(rows: Rows) -> Self {
        Transform::from_rows(rows.m)
    }
}

impl From<Transform> for Rows {
    fn from(t: Transform) -> Self {
        let v = t.to_row_major();
        Rows { m: [[v[0], v[1], v[2], v[3]], [v[4], v[5], v[6], v[7]], [v[8], v[9], v[10], v[11]]] }
    }
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl From<Isometry3<f64>> for Transform {
    fn from(iso: Isometry3<f64>) -> Self {
        Transform::new(*iso.rotation.to_rotation_matrix().matrix(), iso.translation.vector)
    }
}

/// The homogeneous 4×4 matrix.
impl From<Transform> for Matrix4<f64> {
    fn from(t: Transform) -> Self {
        t.rotation.to_homogeneous().append_translation(&t.translation)
    }
}

impl Transform {
    pub const IDENTITY: Transform =
        Transform::from_rows([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]]);

    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Transform { rotation, translation }
    }

    /// From the rows of `[R | t]` (a `const fn`, for frame conventions).
    pub const fn from_rows(m: [[f64; 4]; 3]) -> Self {
        Transform {
            rotation: Matrix3::new(m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2]),
            translation: Vector3::new(m[0][3], m[1][3], m[2][3]),
        }
    }

    /// From 12 row-major values (the KITTI `poses.txt` / `calib.txt` layout).
    pub fn from_row_major(v: &[f64; 12]) -> Self {
        Transform::from_rows([[v[0], v[1], v[2], v[3]], [v[4], v[5], v[6], v[7]], [v[8], v[9], v[10], v[11]]])
    }

    /// The 12 row-major values, the inverse of [`Transform::from_row_major`].
    pub fn to_row_major(&self) -> [f64; 12] {
        let (r, t) = (&self.rotation, &self.translation);
        std::array::from_fn(|k| if k % 4 == 3 { t[k / 4] } else { r[(k / 4, k % 4)] })
    }

    pub fn from_translation(t: [f64; 3]) -> Self {
        Transform::new(Matrix3::identity(), t.into())
    }

    /// From a translation and a unit quaternion `(x, y, z, w)`; the quaternion is normalised.
    pub fn from_translation_quaternion(t: [f64; 3], q: [f64; 4]) -> Self {
        // Written out rather than nalgebra's `to_rotation_matrix`: its norm
        // ((x² + z²) + (y² + w²)) and diagonal (w² + x² − y² − z²) round
        // differently, and maps from quaternion poses (TartanAir, bags, TF)
        // must stay bit-identical.
        let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
        let (x, y, z, w) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
        Transform::from_rows([
            [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w), t[0]],
            [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w), t[1]],
            [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y), t[2]],
        ])
    }

    /// `self · other` (apply `other` first).
    pub fn compose(&self, other: &Transform) -> Transform {
        Transform::new(self.rotation * other.rotation, self.rotation * other.translation + self.translation)
    }

    /// The inverse of a rigid transform (rotation part assumed orthonormal).
    pub fn inverse(&self) -> Transform {
        let rt = self.rotation.transpose();
        Transform::new(rt, -(rt * self.translation))
    }

    /// The rotation part `R`.
    pub fn rotation(&self) -> &Matrix3<f64> {
        &self.rotation
    }

    /// The rotation as a unit quaternion (nearest to `R` when it is not exactly orthonormal).
    pub fn unit_quaternion(&self) -> UnitQuaternion<f64> {
        // nalgebra branches on the trace and the largest diagonal entry, so half
        // turns (trace −1) come out right; renormalised as `R` may be slightly off.
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(self.rotation));
        UnitQuaternion::from_quaternion(q.into_inner())
    }

    /// The unit quaternion `(x, y, z, w)` of the rotation.
    pub fn quaternion(&self) -> [f64; 4] {
        self.unit_quaternion().coords.into()
    }

    /// The angle (radians) of the rotation between `self` and `other`: trace(Rᵀ R') = 1 + 2 cos θ.
    pub fn rotation_angle_to(&self, other: &Transform) -> f64 {
        // The Frobenius inner product is trace(Rᵀ R').
        let trace = self.rotation.dot(&other.rotation);
        ((trace - 1.0) / 2.0).clamp(-1.0, 1.0).acos()
    }

    pub fn translation(&self) -> [f64; 3] {
        self.translation.into()
    }

    /// `R p + t`. nalgebra multiplies column by column, so each coordinate is
    /// `((r0·x + r1·y) + r2·z) + t`, the order the maps were always made with.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        (self.rotation * Vector3::from(p) + self.translation).into()
    }

    /// `R v`: a direction, which the translation does not move.
    pub fn rotate(&self, v: [f64; 3]) -> [f64; 3] {
        (self.rotation * Vector3::from(v)).into()
    }

    /// Transform an `f32` point in double precision and round the result to `f32`.
    pub fn apply_f32(&self, p: [f32; 3]) -> [f32; 3] {
        let q = self.apply([p[0] as f64, p[1] as f64, p[2] as f64]);
        [q[0] as f32, q[1] as f32, q[2] as f32]
    }

    pub fn is_identity(&self) -> bool {
        *self == Self::IDENTITY
    }

    /// Why the rotation part is no rotation (not orthonormal within `tol`, a
    /// reflection, or not finite), if it is not.
    pub fn non_rigid(&self, tol: f64) -> Option<String> {
        let r = &self.rotation;
        if !r.iter().chain(self.translation.iter()).all(|v| v.is_finite()) {
            return Some("it is not finite".into());
        }
        let off = (r.transpose() * r - Matrix3::identity()).abs().max();
        if off > tol {
            return Some(format!("its rotation is scaled or degenerate (RᵀR differs from I by {off:.3})"));
        }
        (r.determinant() < 0.0).then(|| "its rotation is a reflection (det R < 0)".into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn assert_same_rotation(a: &Transform, b: &Transform, what: &str) {
        assert!((a.rotation - b.rotation).amax() < 1e-12, "{what}: {a:?} vs {b:?}");
    }

    /// `q` and `-q` are the same rotation.
    fn assert_same_quaternion(a: [f64; 4], b: [f64; 4], what: &str) {
        let dot: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((dot.abs() - 1.0).abs() < 1e-12, "{what}: {a:?} vs {b:?}");
    }

    #[test]
    fn compose_with_inverse_is_identity() {
        let t = Transform::from_translation_quaternion([1.0, -2.0, 3.0], [0.1, 0.2, 0.3, 0.9]);
        let id = t.compose(&t.inverse()).to_row_major();
        for (k, v) in id.iter().enumerate() {
            let want = if k % 5 == 0 { 1.0 } else { 0.0 };
            assert!((v - want).abs() < 1e-12, "{k}: {v}");
        }
    }

    #[test]
    fn quaternion_round_trips_and_angles() {
        for q in [[0.0, 0.0, 0.0, 1.0], [0.1, -0.7, 0.3, 0.6], [0.5, 0.5, -0.5, 0.5]] {
            let t = Transform::from_translation_quaternion([1.0, 2.0, 3.0], q);
            let back = Transform::from_translation_quaternion([1.0, 2.0, 3.0], t.quaternion());
            assert_same_rotation(&t, &back, &format!("{q:?}"));
        }
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let quarter = Transform::from_translation_quaternion([5.0, 0.0, 0.0], [0.0, 0.0, h, h]);
        assert!((Transform::IDENTITY.rotation_angle_to(&quarter) - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        assert_eq!(quarter.rotation_angle_to(&quarter), 0.0);
    }

    /// The sign of each component must come from the off-diagonal sums when
    /// the rotation is a half turn (its antisymmetric part vanishes).
    #[test]
    fn half_turns_about_mixed_sign_axes_round_trip() {
        let axes: [[f64; 3]; 7] = [
            [1.0, -1.0, 0.0],
            [1.0, 1.0, -1.0],
            [-1.0, 1.0, 1.0],
            [1.0, -1.0, 1.0],
            [0.0, 1.0, -1.0],
            [-2.0, 0.5, 1.0],
            [0.3, -0.9, -0.2],
        ];
        for axis in axes {
            let n = Vector3::from(axis).normalize();
            let half = std::f64::consts::FRAC_PI_2;
            let q = [n.x * half.sin(), n.y * half.sin(), n.z * half.sin(), half.cos()];
            let t = Transform::from_translation_quaternion([0.0; 3], q);
            let back = t.quaternion();
            assert_same_quaternion(q, back, &format!("axis {axis:?}"));
            assert_same_rotation(&t, &Transform::from_translation_quaternion([0.0; 3], back), &format!("{axis:?}"));
            // A half turn about n keeps n and reverses what is orthogonal to it.
            let p = t.apply(axis);
            assert!(p.iter().zip(axis).all(|(a, b)| (a - b).abs() < 1e-12), "{axis:?} → {p:?}");
        }
    }

    proptest! {
        #[test]
        fn random_rotations_round_trip(x in -1.0..1.0f64, y in -1.0..1.0f64, z in -1.0..1.0f64, w in -1.0..1.0f64) {
            let n = (x * x + y * y + z * z + w * w).sqrt();
            prop_assume!(n > 0.1);
            let q = [x / n, y / n, z / n, w / n];
            let t = Transform::from_translation_quaternion([x, y, z], q);
            let back = t.quaternion();
            assert_same_quaternion(q, back, "random");
            assert_same_rotation(&t, &Transform::from_translation_quaternion([x, y, z], back), "random");
        }

        /// Maps stay bit-identical only if `apply` and `compose` keep the row
        /// order `r0·x + r1·y + r2·z + t` (and `inverse` its `−Rᵀt`), also for
        /// matrices that are not rotations.
        #[test]
        fn apply_and_compose_keep_the_operation_order(
            a in proptest::array::uniform12(-10.0..10.0f64),
            b in proptest::array::uniform12(-10.0..10.0f64),
            p in proptest::array::uniform3(-100.0..100.0f64),
        ) {
            let (ta, tb) = (Transform::from_row_major(&a), Transform::from_row_major(&b));
            // Row i of a's R times v, left to right.
            let dot = |i: usize, v: [f64; 3]| a[4 * i] * v[0] + a[4 * i + 1] * v[1] + a[4 * i + 2] * v[2];
            let want = [0, 1, 2].map(|i| dot(i, p) + a[4 * i + 3]);
            prop_assert_eq!(ta.apply(p).map(f64::to_bits), want.map(f64::to_bits));
            let c = ta.compose(&tb).to_row_major();
            for (k, v) in c.iter().enumerate() {
                let (i, j) = (k / 4, k % 4);
                let column = dot(i, [b[j], b[4 + j], b[8 + j]]);
                let want = if j == 3 { column + a[4 * i + 3] } else { column };
                prop_assert_eq!(v.to_bits(), want.to_bits(), "entry {}", k);
            }
            let inv = ta.inverse().translation();
            let want = [0, 1, 2].map(|i| -(a[i] * a[3] + a[4 + i] * a[7] + a[8 + i] * a[11]));
            prop_assert_eq!(inv.map(f64::to_bits), want.map(f64::to_bits));
        }
    }

    #[test]
    fn quaternion_rotates_x_to_y_for_90_degrees_about_z() {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let t = Transform::from_translation_quaternion([0.0; 3], [0.0, 0.0, h, h]);
        let p = t.apply([1.0, 0.0, 0.0]);
        assert!((p[0]).abs() < 1e-12 && (p[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn serialises_as_rows_and_converts_to_nalgebra() {
        let t = Transform::from_row_major(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0]);
        let json = serde_json::to_string(&t).unwrap();
        assert_eq!(json, r#"{"m":[[1.0,2.0,3.0,4.0],[5.0,6.0,7.0,8.0],[9.0,10.0,11.0,12.0]]}"#);
        assert_eq!(serde_json::from_str::<Transform>(&json).unwrap(), t);
        let m = Matrix4::from(t);
        assert_eq!((m[(1, 2)], m[(2, 3)], m[(3, 3)], m[(3, 0)]), (7.0, 12.0, 1.0, 0.0));
        let iso = Isometry3::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
        let p = Transform::from(iso).apply([1.0, 0.0, 0.0]);
        assert!((p[0] - 1.0).abs() < 1e-12 && (p[1] - 3.0).abs() < 1e-12 && (p[2] - 3.0).abs() < 1e-12);
    }
}
