//! The sparse kernel integrated along a line: what a beam's free segment gives
//! a cell in dense free space.
//!
//! For a cell at distance `b` from a beam's line and a segment running from
//! `τ₀` to `τ₁` along it (measured from the cell's foot point), the evidence
//! is `∫ k(√(b² + τ²)) dτ = G(b², τ₁) − G(b², τ₀)` with the primitive
//! `G(b², τ) = ∫₀^τ k(√(b² + σ²)) dσ`, odd in `τ` and constant beyond the
//! support. `G` of the unit kernel is tabulated over `(b²/ell², τ/ell)` in
//! `[0, 1]²` and interpolated bilinearly; a kernel of `sf2`, `ell` scales it by
//! `sf2·ell`.

use std::sync::OnceLock;

use crate::kernel::SparseKernel;

/// Table intervals per axis.
const STEPS: usize = 256;
/// Gauss–Legendre nodes and weights on [−1, 1] (5 points: exact to degree 9).
const GAUSS: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

/// `G` of the unit kernel on the table lattice, row `i` at `b² = i/STEPS`.
fn unit_table() -> &'static [f32] {
    static TABLE: OnceLock<Vec<f32>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let unit = SparseKernel { sf2: 1.0, ell: 1.0 };
        let mut table = Vec::with_capacity((STEPS + 1) * (STEPS + 1));
        for i in 0..=STEPS {
            let b2 = i as f64 / STEPS as f64;
            // The integrand ends at the support's edge: intervals are split there
            // so every quadrature sees a smooth function.
            let edge = (1.0 - b2).max(0.0).sqrt();
            let f = |s: f64| unit.value((b2 + s * s).sqrt());
            let quad = |lo: f64, hi: f64| -> f64 {
                let (mid, half) = ((lo + hi) / 2.0, (hi - lo) / 2.0);
                GAUSS.iter().map(|&(x, w)| w * f(mid + half * x)).sum::<f64>() * half
            };
            let mut sum = 0.0;
            table.push(0.0);
            for j in 0..STEPS {
                let (lo, hi) = (j as f64 / STEPS as f64, (j + 1) as f64 / STEPS as f64);
                sum += if lo < edge && edge < hi { quad(lo, edge) } else { quad(lo, hi.min(edge.max(lo))) };
                table.push(sum as f32);
            }
        }
        table
    })
}

/// `∫ k` over the whole line at each table row: `2·G(b², ∞)` of the unit kernel.
fn unit_chords() -> &'static [f32] {
    static CHORDS: OnceLock<Vec<f32>> = OnceLock::new();
    CHORDS.get_or_init(|| (0..=STEPS).map(|i| 2.0 * unit_table()[i * (STEPS + 1) + STEPS]).collect())
}

/// The line integral of one kernel, ready for the inner loop.
#[derive(Clone, Copy)]
pub struct LineKernel {
    table: &'static [f32],
    chords: &'static [f32],
    /// `sf2·ell`: the unit primitive's scale.
    scale: f32,
    inv_ell: f32,
    inv_ell_sq: f32,
    pub(super) ell_sq: f32,
}

impl LineKernel {
    pub fn new(kernel: &SparseKernel) -> Self {
        LineKernel {
            table: unit_table(),
            chords: unit_chords(),
            scale: (kernel.sf2 * kernel.ell) as f32,
            inv_ell: (1.0 / kernel.ell) as f32,
            inv_ell_sq: (1.0 / (kernel.ell * kernel.ell)) as f32,
            ell_sq: (kernel.ell * kernel.ell) as f32,
        }
    }

    /// `∫_{τ₀}^{τ₁} k(√(b² + τ²)) dτ` for `b² < ell²`.
    #[inline]
    pub fn segment(&self, b2: f32, t0: f32, t1: f32) -> f32 {
        let u = (b2 * self.inv_ell_sq).min(1.0) * STEPS as f32;
        let i = (u as usize).min(STEPS - 1);
        let fu = u - i as f32;
        (self.primitive(i, fu, t1) - self.primitive(i, fu, t0)) * self.scale
    }

    /// `∫ k(√(b² + τ²)) dτ` over the whole line, for `b² < ell²`: a cell
    /// whose support the segment crosses from side to side.
    #[inline]
    pub fn chord(&self, b2: f32) -> f32 {
        let u = (b2 * self.inv_ell_sq).min(1.0) * STEPS as f32;
        let i = (u as usize).min(STEPS - 1);
        let fu = u - i as f32;
        (self.chords[i] + (self.chords[i + 1] - self.chords[i]) * fu) * self.scale
    }

    /// The unit primitive at row fraction `i + fu` and `τ`, odd in `τ`.
    #[inline]
    fn primitive(&self, i: usize, fu: f32, t: f32) -> f32 {
        let v = (t.abs() * self.inv_ell).min(1.0) * STEPS as f32;
        let j = (v as usize).min(STEPS - 1);
        let fv = v - j as f32;
        let row = |r: usize| {
            let at = r * (STEPS + 1) + j;
            self.table[at] + (self.table[at + 1] - self.table[at]) * fv
        };
        let g = row(i) + (row(i + 1) - row(i)) * fu;
        g.copysign(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The integral by the midpoint rule on `steps` pieces.
    fn brute(kernel: &SparseKernel, b: f64, t0: f64, t1: f64, steps: usize) -> f64 {
        let h = (t1 - t0) / steps as f64;
        (0..steps).map(|i| kernel.value((b * b + (t0 + (i as f64 + 0.5) * h).powi(2)).sqrt()) * h).sum()
    }

    #[test]
    fn segments_match_fine_sums() {
        for kernel in [SparseKernel { sf2: 1.0, ell: 0.2 }, SparseKernel { sf2: 10.0, ell: 0.3 }] {
            let line = LineKernel::new(&kernel);
            let mut worst: f64 = 0.0;
            for &(b, t0, t1) in
                &[(0.0, -1.0, 1.0), (0.05, -0.07, 0.13), (0.11, 0.02, 0.5), (0.19, -0.3, -0.01), (0.0, 0.0, 0.04)]
            {
                let (b, t0, t1) = (b * kernel.ell / 0.2, t0 * kernel.ell / 0.2, t1 * kernel.ell / 0.2);
                let want = brute(&kernel, b, t0, t1, 200_000);
                let got = line.segment((b * b) as f32, t0 as f32, t1 as f32) as f64;
                worst = worst.max((got - want).abs() / kernel.sf2);
            }
            assert!(worst < 1e-5, "worst error {worst} per unit sf2 at ell {}", kernel.ell);
        }
    }

    #[test]
    fn the_primitive_is_odd_and_ends_at_the_support() {
        let line = LineKernel::new(&SparseKernel { sf2: 1.0, ell: 0.2 });
        assert_eq!(line.segment(0.01, -0.1, 0.1), 2.0 * line.segment(0.01, 0.0, 0.1));
        assert_eq!(line.segment(0.01, 0.5, 9.0), 0.0);
        assert_eq!(line.segment(0.0, -0.2, 0.2), line.segment(0.0, -7.0, 7.0));
        for b2 in [0.0, 0.0123, 0.03, 0.0399] {
            assert!((line.chord(b2) - line.segment(b2, -1.0, 1.0)).abs() < 1e-7);
        }
    }
}
