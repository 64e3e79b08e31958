//! Eigen-decomposition of a symmetric 3×3 matrix (cyclic Jacobi rotations).
//!
//! Only the plane fit needs it; Jacobi is exact to rounding for such small
//! matrices, has no special cases for repeated eigenvalues and is deterministic.

/// Eigenvalues in ascending order and their unit eigenvectors (`vectors[k]` belongs to `values[k]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SymmetricEigen3 {
    pub values: [f64; 3],
    pub vectors: [[f64; 3]; 3],
}

/// Decomposes the symmetric matrix `a` (only its upper triangle is read).
pub fn symmetric_eigen3(a: [[f64; 3]; 3]) -> SymmetricEigen3 {
    let mut m = [[a[0][0], a[0][1], a[0][2]], [a[0][1], a[1][1], a[1][2]], [a[0][2], a[1][2], a[2][2]]];
    // Columns of v are the eigenvectors.
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _sweep in 0..32 {
        let off = m[0][1].abs() + m[0][2].abs() + m[1][2].abs();
        let scale = m[0][0].abs() + m[1][1].abs() + m[2][2].abs();
        // Off-diagonal mass at rounding level: the diagonal holds the eigenvalues.
        if off <= 1e-14 * scale || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if m[p][q] == 0.0 {
                continue;
            }
            // Rotation angle that zeroes m[p][q] (numerically stable form).
            let theta = (m[q][q] - m[p][p]) / (2.0 * m[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            rotate(&mut m, &mut v, p, q, c, s);
        }
    }
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| m[i][i].total_cmp(&m[j][j]));
    let values = order.map(|k| m[k][k]);
    let vectors = order.map(|k| [v[0][k], v[1][k], v[2][k]]);
    SymmetricEigen3 { values, vectors }
}

/// Applies the Jacobi rotation `J(p, q, c, s)`: `m ← Jᵀ m J`, `v ← v J`.
fn rotate(m: &mut [[f64; 3]; 3], v: &mut [[f64; 3]; 3], p: usize, q: usize, c: f64, s: f64) {
    for row in m.iter_mut() {
        let (mkp, mkq) = (row[p], row[q]);
        row[p] = c * mkp - s * mkq;
        row[q] = s * mkp + c * mkq;
    }
    let (row_p, row_q) = (m[p], m[q]);
    for k in 0..3 {
        m[p][k] = c * row_p[k] - s * row_q[k];
        m[q][k] = s * row_p[k] + c * row_q[k];
    }
    for row in v.iter_mut() {
        let (vp, vq) = (row[p], row[q]);
        row[p] = c * vp - s * vq;
        row[q] = s * vp + c * vq;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_eigenpairs_of_a_dense_symmetric_matrix() {
        let a = [[4.0, 1.0, 0.5], [1.0, 3.0, -0.7], [0.5, -0.7, 1.0]];
        let e = symmetric_eigen3(a);
        assert!(e.values[0] <= e.values[1] && e.values[1] <= e.values[2]);
        for k in 0..3 {
            let x = e.vectors[k];
            for (i, row) in a.iter().enumerate() {
                let ax = row[0] * x[0] + row[1] * x[1] + row[2] * x[2];
                assert!((ax - e.values[k] * x[i]).abs() < 1e-12, "pair {k} row {i}");
            }
            let norm = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
            assert!((norm - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn diagonal_matrix_is_sorted() {
        let e = symmetric_eigen3([[3.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0]]);
        assert_eq!(e.values, [1.0, 2.0, 3.0]);
        assert_eq!(e.vectors[0], [0.0, 1.0, 0.0]);
    }
}
