//! The sparse kernel of Melkumyan & Ramos and its lookup table for hot loops.
//!
//! `k(d) = sf2·[(2 + cos 2πr)(1 − r)/3 + sin(2πr)/(2π)]` with `r = d/ell`,
//! zero for `r ≥ 1`.

use serde::{Deserialize, Serialize};

use crate::error::{MapError, Result};

/// Kernel parameters: signal variance `sf2` and length scale `ell` (metres).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SparseKernel {
    pub sf2: f64,
    pub ell: f64,
}

impl SparseKernel {
    pub fn new(sf2: f64, ell: f64) -> Result<Self> {
        if !(sf2.is_finite() && sf2 > 0.0) {
            return Err(MapError::param("sf2", format!("must be positive, got {sf2}")));
        }
        if !(ell.is_finite() && ell > 0.0) {
            return Err(MapError::param("ell", format!("must be positive, got {ell}")));
        }
        Ok(SparseKernel { sf2, ell })
    }

    /// The kernel in double precision.
    pub fn value(&self, d: f64) -> f64 {
        let r = d / self.ell;
        if !(0.0..1.0).contains(&r) {
            return 0.0;
        }
        let t = 2.0 * std::f64::consts::PI * r;
        (self.sf2 * ((2.0 + t.cos()) * (1.0 - r) / 3.0 + t.sin() / (2.0 * std::f64::consts::PI))).max(0.0)
    }

    /// The original's single-precision evaluation: π as 3.1415926, no `r < 1`
    /// test, negative values clamped to zero (so `k = 0` for `r ≳ 0.99`).
    pub fn value_la3dm(&self, d: f32) -> f32 {
        // The original's literal, kept for bit-level parity.
        #[allow(clippy::approx_constant)]
        const PI: f32 = 3.141_592_6;
        let r = d / self.ell as f32;
        let t = 2.0 * PI * r;
        let k = self.sf2 as f32 * ((2.0 + t.cos()) * (1.0 - r) / 3.0 + t.sin() / (2.0 * PI));
        k.max(0.0)
    }

    /// [`SparseKernel::value_la3dm`] at squared distance `d2`, zero outside the support.
    #[inline]
    pub fn weight_la3dm_sq(&self, d2: f32) -> f32 {
        if !(d2 < (self.ell * self.ell) as f32) {
            return 0.0;
        }
        self.value_la3dm(d2.sqrt())
    }
}

/// Which evaluation of the kernel a table reproduces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KernelForm {
    /// Double precision, positive on the whole open support.
    Exact,
    /// The original's float32 formula (zero from r ≈ 0.99 on).
    La3dm,
}

const TABLE_INTERVALS: usize = 4096;

/// `k` tabulated over `d²` with linear interpolation: no sqrt, sin or cos in
/// the inner loop. The error against the formula is below 1e-6·sf2.
#[derive(Clone, Debug)]
pub struct KernelTable {
    /// `Some` for the la3dm form, evaluated directly so zeros fall exactly where the original's do.
    direct: Option<SparseKernel>,
    ell_sq: f32,
    scale: f32,
    /// Per interval end, `k` there and its step to the next end: one 8-byte
    /// read per lookup. Fixed length, so the clamped index of `interpolate`
    /// needs no bounds check.
    knots: Box<[[f32; 2]; TABLE_INTERVALS + 3]>,
    /// Tabulated form: `at_sq(d²) > 0` exactly when `d² < positive_below`.
    positive_below: Option<f32>,
}

impl KernelTable {
    pub fn new(kernel: &SparseKernel, form: KernelForm) -> Self {
        let ell_sq = kernel.ell * kernel.ell;
        // Two trailing zeros: `interpolate` clamps its index there instead of branching.
        let values: Vec<f32> = (0..=TABLE_INTERVALS + 2)
            .map(|i| {
                if i > TABLE_INTERVALS {
                    return 0.0;
                }
                let d = (ell_sq * i as f64 / TABLE_INTERVALS as f64).sqrt();
                match form {
                    KernelForm::Exact => kernel.value(d) as f32,
                    KernelForm::La3dm => kernel.value_la3dm(d as f32),
                }
            })
            .collect();
        // The step is the `b − a` of a + f·(b − a), computed once: the same bits.
        let knots: Vec<[f32; 2]> =
            (0..values.len()).map(|i| [values[i], values.get(i + 1).map_or(0.0, |&b| b - values[i])]).collect();
        let mut table = KernelTable {
            direct: (form == KernelForm::La3dm).then_some(*kernel),
            ell_sq: ell_sq as f32,
            scale: TABLE_INTERVALS as f32 / ell_sq as f32,
            knots: knots.into_boxed_slice().try_into().expect("one knot per interval end"),
            positive_below: None,
        };
        if table.direct.is_none() {
            table.positive_below = Some(table.first_zero());
        }
        table
    }

    /// The smallest `d² ≥ 0` where the tabulated kernel is 0. The table is
    /// positive below the support's end and the interpolation does not
    /// increase with `d²` (each step rounds monotonically), so the kernel is
    /// positive exactly below it. Found by bisection over the bit patterns of
    /// non-negative floats, which order like the floats.
    fn first_zero(&self) -> f32 {
        let (mut lo, mut hi) = (0u32, self.ell_sq.to_bits());
        debug_assert!(self.at_sq(0.0) > 0.0 && self.at_sq(self.ell_sq) == 0.0);
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if self.at_sq(f32::from_bits(mid)) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        f32::from_bits(hi)
    }

    /// Whether `k(d²) > 0`, without evaluating it where the table allows.
    #[inline]
    pub fn positive_sq(&self, d2: f32) -> bool {
        match self.positive_below {
            Some(t) => d2 < t,
            None => self.at_sq(d2) > 0.0,
        }
    }

    /// Squared support radius.
    #[inline]
    pub fn support_sq(&self) -> f32 {
        self.ell_sq
    }

    /// `k` at squared distance `d2`; zero outside the support.
    #[inline]
    pub fn at_sq(&self, d2: f32) -> f32 {
        match &self.direct {
            Some(k) => k.weight_la3dm_sq(d2),
            None if d2 < self.ell_sq => self.interpolate(d2),
            None => 0.0,
        }
    }

    /// The la3dm kernel, when this table reproduces it (evaluated directly, not interpolated).
    pub fn direct(&self) -> Option<&SparseKernel> {
        self.direct.as_ref()
    }

    /// The tabulated kernel at `d2 ≥ 0`, without a data-dependent branch:
    /// beyond the support the clamped index reads the trailing zeros.
    #[inline(always)]
    pub fn interpolate(&self, d2: f32) -> f32 {
        // `min` also maps NaN to the clamp, so `x` is in [0, TABLE_INTERVALS + 1].
        let x = (d2 * self.scale).min(TABLE_INTERVALS as f32 + 1.0).max(0.0);
        // SAFETY: `x` is finite and in [0, TABLE_INTERVALS + 1] (see above), so it fits an i32;
        // this skips the saturation fix-ups of `as`.
        let i = unsafe { x.to_int_unchecked::<i32>() };
        let f = x - i as f32;
        let [a, step] = self.knots[i as usize];
        a + f * step
    }

    /// [`KernelTable::interpolate`] of four squared distances (a row of cells),
    /// bit for bit: the same operations in 4-lane SSE2, part of every x86-64.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub fn interpolate4(&self, d2: [f32; 4]) -> [f32; 4] {
        use std::arch::x86_64::*;
        let i_max = TABLE_INTERVALS as f32 + 1.0;
        // SAFETY: SSE2 is part of the x86-64 baseline, so these instructions always exist;
        // no intrinsic here touches memory.
        let (f, i) = unsafe {
            let x = _mm_mul_ps(bytemuck::cast(d2), _mm_set1_ps(self.scale));
            // minps returns its second operand for NaN, as `f32::min` does here.
            let x = _mm_max_ps(_mm_min_ps(x, _mm_set1_ps(i_max)), _mm_setzero_ps());
            let i = _mm_cvttps_epi32(x);
            (_mm_sub_ps(x, _mm_cvtepi32_ps(i)), bytemuck::cast::<__m128i, [i32; 4]>(i))
        };
        // SAFETY: each lane of `x` is in [0, TABLE_INTERVALS + 1], so `i` indexes the
        // table's TABLE_INTERVALS + 3 knots; a knot is 8 bytes, read as one f64 lane.
        unsafe {
            let knot = |l: usize| _mm_castpd_ps(_mm_load_sd(self.knots.get_unchecked(i[l] as usize).as_ptr().cast()));
            // [a0 a1 s0 s1] and [a2 a3 s2 s3] → values [a0..a3] and steps [s0..s3].
            let (lo, hi) = (_mm_unpacklo_ps(knot(0), knot(1)), _mm_unpacklo_ps(knot(2), knot(3)));
            let (a, step) = (_mm_movelh_ps(lo, hi), _mm_movehl_ps(hi, lo));
            bytemuck::cast(_mm_add_ps(a, _mm_mul_ps(f, step)))
        }
    }

    /// [`KernelTable::interpolate`] of four squared distances.
    #[cfg(not(target_arch = "x86_64"))]
    #[inline(always)]
    pub fn interpolate4(&self, d2: [f32; 4]) -> [f32; 4] {
        d2.map(|d| self.interpolate(d))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_values_from_the_original() {
        let k = SparseKernel::new(1.0, 1.0).unwrap();
        let cases = [(0.0, 1.0), (0.1, 0.9363), (0.25, 0.6592), (0.5, 0.1667), (0.75, 0.00751)];
        for (d, want) in cases {
            assert!((k.value(d) - want).abs() < 5e-5, "k({d}) = {}", k.value(d));
            assert!((k.value_la3dm(d as f32) as f64 - want).abs() < 5e-5);
        }
        assert!((k.value(0.9) - 8.5e-5).abs() < 1e-6);
        for d in [1.0, 1.2, 5.0] {
            assert_eq!(k.value(d), 0.0);
            assert_eq!(k.value_la3dm(d as f32), 0.0);
        }
    }

    #[test]
    fn the_positive_test_agrees_with_the_kernel() {
        for (sf2, ell) in [(1.0, 1.0), (10.0, 0.3), (0.5, 0.15)] {
            let t = KernelTable::new(&SparseKernel::new(sf2, ell).unwrap(), KernelForm::Exact);
            let edge = t.positive_below.unwrap();
            let near = (edge.to_bits() - 5000..edge.to_bits() + 5000).map(f32::from_bits);
            let spread = (0..200_000).map(|i| i as f32 / 200_000.0 * 1.2 * t.support_sq());
            for d2 in near.chain(spread).chain([0.0, f32::NAN, f32::INFINITY]) {
                assert_eq!(t.positive_sq(d2), t.at_sq(d2) > 0.0, "d² = {d2} (sf2 {sf2}, ell {ell})");
            }
        }
        let la3dm = KernelTable::new(&SparseKernel::new(10.0, 0.3).unwrap(), KernelForm::La3dm);
        assert!(la3dm.positive_below.is_none());
    }

    #[test]
    fn reference_values_scale_with_ell_and_sf2() {
        let k = SparseKernel::new(10.0, 0.3).unwrap();
        assert!((k.value(0.3 * 0.25) - 6.592).abs() < 5e-4);
        assert_eq!(k.value(0.3), 0.0);
    }

    #[test]
    fn float32_formula_vanishes_near_the_support_edge() {
        let k = SparseKernel::new(1.0, 1.0).unwrap();
        for i in 0..=100 {
            let r = 0.99 + 0.0001 * i as f32;
            assert_eq!(k.value_la3dm(r), 0.0, "r = {r}");
        }
    }

    #[test]
    fn table_matches_the_formula() {
        for (sf2, ell) in [(1.0, 1.0), (10.0, 0.3), (1.0, 0.2)] {
            let k = SparseKernel::new(sf2, ell).unwrap();
            let t = KernelTable::new(&k, KernelForm::Exact);
            let mut worst = 0.0f64;
            for i in 0..20_000 {
                let d = ell * i as f64 / 20_000.0;
                let err = (t.at_sq((d * d) as f32) as f64 - k.value(d)).abs();
                worst = worst.max(err);
            }
            assert!(worst < 1e-6 * sf2, "sf2 {sf2} ell {ell}: worst error {worst}");
            assert_eq!(t.at_sq((ell * ell) as f32), 0.0);
            assert_eq!(t.at_sq(f32::NAN), 0.0);
            for d2 in [(ell * ell) as f32, 4.0 * (ell * ell) as f32, 1e30, f32::INFINITY] {
                assert_eq!(t.interpolate(d2), 0.0, "{d2}");
            }
            for i in 0..1000 {
                let d2 = (ell * ell) as f32 * i as f32 / 1000.0;
                assert_eq!(t.interpolate(d2), t.at_sq(d2));
            }
        }
    }

    #[test]
    fn four_lanes_equal_one_at_a_time() {
        let t = KernelTable::new(&SparseKernel::new(10.0, 0.3).unwrap(), KernelForm::Exact);
        let e = t.support_sq();
        for i in 0..2000 {
            let d: [f32; 4] = std::array::from_fn(|l| e * (i * 4 + l) as f32 / 7000.0);
            assert_eq!(t.interpolate4(d).map(f32::to_bits), d.map(|x| t.interpolate(x).to_bits()), "{d:?}");
        }
        let odd = [f32::NAN, f32::INFINITY, 4.0 * e, 0.0];
        assert_eq!(t.interpolate4(odd).map(f32::to_bits), odd.map(|x| t.interpolate(x).to_bits()));
    }

    #[test]
    fn parameters_are_validated() {
        assert!(SparseKernel::new(0.0, 0.3).is_err());
        assert!(SparseKernel::new(1.0, -1.0).is_err());
        assert!(SparseKernel::new(1.0, f64::NAN).is_err());
    }
}
