//! The geometric filters of the traversability chain.
//!
//! Each filter reads the elevation layer (and, for roughness, the normals)
//! and writes one value per cell. Cells of unknown elevation stay unknown
//! (`NaN`); neighbours of unknown elevation are skipped. Rows are processed
//! in parallel and every cell is computed independently in a fixed order, so
//! the output does not depend on the number of threads.

pub mod normals;
pub mod roughness;
pub mod slope;
pub mod step;

use rayon::prelude::*;

use crate::grid::GridGeometry;

/// The score rule shared by the three filters: `1 − value/critical` below the
/// critical value, 0 at or above it; `NaN` stays `NaN`.
pub fn critical_score(value: f32, critical: f64) -> f32 {
    if value.is_nan() {
        f32::NAN
    } else if (value as f64) < critical {
        (1.0 - value as f64 / critical) as f32
    } else {
        0.0
    }
}

/// Evaluates `cell(ix, iy)` for every cell, rows in parallel, row-major output.
pub(crate) fn per_cell<T, F>(geometry: &GridGeometry, fill: T, cell: F) -> Vec<T>
where
    T: Send + Sync + Clone,
    F: Fn(usize, usize) -> T + Sync,
{
    let nx = geometry.size()[0];
    let mut out = vec![fill; geometry.len()];
    out.par_chunks_mut(nx).enumerate().for_each(|(iy, row)| {
        for (ix, value) in row.iter_mut().enumerate() {
            *value = cell(ix, iy);
        }
    });
    out
}

/// Like [`per_cell`], with a per-row scratch buffer (reused across the row's cells).
pub(crate) fn per_cell_with_scratch<T, S, F>(geometry: &GridGeometry, fill: T, cell: F) -> Vec<T>
where
    T: Send + Sync + Clone,
    S: Default,
    F: Fn(usize, usize, &mut S) -> T + Sync,
{
    let nx = geometry.size()[0];
    let mut out = vec![fill; geometry.len()];
    out.par_chunks_mut(nx).enumerate().for_each(|(iy, row)| {
        let mut scratch = S::default();
        for (ix, value) in row.iter_mut().enumerate() {
            *value = cell(ix, iy, &mut scratch);
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn critical_score_is_linear_below_and_zero_above() {
        assert_eq!(critical_score(0.0, 1.0), 1.0);
        assert!((critical_score(0.25, 1.0) - 0.75).abs() < 1e-7);
        assert_eq!(critical_score(1.0, 1.0), 0.0);
        assert_eq!(critical_score(3.0, 1.0), 0.0);
        assert!(critical_score(f32::NAN, 1.0).is_nan());
    }
}
