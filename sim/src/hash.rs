//! Counter-based randomness and smooth noise.
//!
//! Every random number of the synthetic world is a pure function of the seed, a
//! stream tag and integer indices (frame, ray, lattice cell, ...), never the next
//! draw of a shared generator. That is what makes the outputs bit-identical
//! whatever the number of threads and whatever order rays are processed in.

/// Streams keep independent uses of the same indices apart.
#[derive(Clone, Copy, Debug)]
#[repr(u64)]
pub(crate) enum Stream {
    Layout = 1,
    TerrainNoise = 2,
    FrictionField = 3,
    LidarRange = 4,
    CameraDepth = 5,
    CameraPixel = 6,
    SemanticBlob = 7,
    SemanticStaticBlob = 8,
    TraversabilityBlob = 9,
    TraversabilityStaticBlob = 10,
    SemanticPointNoise = 11,
    TraversabilityPointNoise = 12,
    ConfusionChoice = 13,
    FrictionNoise = 14,
    Texture = 15,
    Moving = 16,
}

pub(crate) use mlmap_core::rng::{mix, unit};

/// A key for (seed, stream, index): fold further indices in with [`combine`].
#[inline]
pub(crate) fn key(seed: u64, stream: Stream, index: u64) -> u64 {
    combine(combine(mix(seed ^ 0x9E37_79B9_7F4A_7C15), stream as u64), index)
}

#[inline]
pub(crate) fn combine(key: u64, value: u64) -> u64 {
    mix(key ^ value.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(0x632B_E59B_D9B4_E019))
}

/// Uniform in `[-1, 1)`.
#[inline]
pub(crate) fn signed_unit(h: u64) -> f64 {
    2.0 * unit(h) - 1.0
}

/// A standard normal draw (Box–Muller on the two 32-bit halves of the hash).
#[inline]
pub(crate) fn gaussian(h: u64) -> f64 {
    let u1 = ((h >> 32) as f64 + 0.5) * (1.0 / 4_294_967_296.0);
    let u2 = (h & 0xFFFF_FFFF) as f64 * (1.0 / 4_294_967_296.0);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A sequential generator for the one-off layout decisions (positions of trees,
/// building widths, ...). Generation is single-threaded, so a counter is enough.
pub(crate) struct LayoutRng {
    key: u64,
    counter: u64,
}

impl LayoutRng {
    pub(crate) fn new(seed: u64) -> Self {
        LayoutRng::from_key(key(seed, Stream::Layout, 0))
    }

    /// A generator of its own for each use (each moving object, ...).
    pub(crate) fn from_key(key: u64) -> Self {
        LayoutRng { key, counter: 0 }
    }

    pub(crate) fn next_u64(&mut self) -> u64 {
        self.counter += 1;
        combine(self.key, self.counter)
    }

    /// Uniform in `[lo, hi)`.
    pub(crate) fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * unit(self.next_u64())
    }

    /// Uniform in `[-amplitude, amplitude)`.
    pub(crate) fn jitter(&mut self, amplitude: f64) -> f64 {
        self.range(-amplitude, amplitude)
    }
}

#[inline]
fn smoothstep_unit(t: f64) -> f64 {
    t * t * (3.0 - 2.0 * t)
}

/// Standard deviations of the raw 2-D and 3-D value noise: lattice values uniform
/// in [-1, 1] (variance 1/3) blended with smoothstep weights, whose squared
/// weights integrate to 26/35 per axis: sqrt((26/35)^d / 3).
const RAW_STD_2D: f64 = 0.428_888_771_398_007_7;
const RAW_STD_3D: f64 = 0.369_655_632_563_745_8;

/// The lattice value at integer coordinates: one mix per lattice point.
#[inline]
fn lattice(key: u64, i: i64, j: i64, k: i64) -> f64 {
    let h = key
        ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (k as u64).wrapping_mul(0x1656_67B1_9E37_79F9);
    signed_unit(mix(h))
}

/// Smooth 2-D value noise with lattice spacing 1, zero mean and unit variance.
pub(crate) fn value_noise2(key: u64, x: f64, y: f64) -> f64 {
    let (fx, fy) = (x.floor(), y.floor());
    let (tx, ty) = (smoothstep_unit(x - fx), smoothstep_unit(y - fy));
    let (ix, iy) = (fx as i64, fy as i64);
    let bottom = lattice(key, ix, iy, 0) * (1.0 - tx) + lattice(key, ix + 1, iy, 0) * tx;
    let top = lattice(key, ix, iy + 1, 0) * (1.0 - tx) + lattice(key, ix + 1, iy + 1, 0) * tx;
    (bottom * (1.0 - ty) + top * ty) / RAW_STD_2D
}

/// Smooth 3-D value noise with lattice spacing 1, zero mean and unit variance.
pub(crate) fn value_noise3(key: u64, p: [f64; 3]) -> f64 {
    let f = [p[0].floor(), p[1].floor(), p[2].floor()];
    let t = [smoothstep_unit(p[0] - f[0]), smoothstep_unit(p[1] - f[1]), smoothstep_unit(p[2] - f[2])];
    let i = [f[0] as i64, f[1] as i64, f[2] as i64];
    let mut raw = 0.0;
    for dz in 0..2i64 {
        let wz = if dz == 0 { 1.0 - t[2] } else { t[2] };
        for dy in 0..2i64 {
            let wy = if dy == 0 { 1.0 - t[1] } else { t[1] };
            let k0 = lattice(key, i[0], i[1] + dy, i[2] + dz);
            let k1 = lattice(key, i[0] + 1, i[1] + dy, i[2] + dz);
            raw += wz * wy * (k0 * (1.0 - t[0]) + k1 * t[0]);
        }
    }
    raw / RAW_STD_3D
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_noise_is_normalised_to_unit_variance() {
        let k = key(3, Stream::TerrainNoise, 0);
        let n = 40_000;
        let (mut s2, mut s3) = (0.0, 0.0);
        for i in 0..n {
            let x = i as f64 * 0.737 + 0.11;
            let y = (i as f64 * 0.3141).sin() * 500.0;
            s2 += value_noise2(k, x, y).powi(2);
            s3 += value_noise3(k, [x, y, i as f64 * 0.071]).powi(2);
        }
        let (v2, v3) = (s2 / n as f64, s3 / n as f64);
        assert!((v2 - 1.0).abs() < 0.08, "2-D variance {v2}");
        assert!((v3 - 1.0).abs() < 0.08, "3-D variance {v3}");
        let f: f64 = 26.0 / 35.0;
        assert!((RAW_STD_2D - (f * f / 3.0).sqrt()).abs() < 1e-12);
        assert!((RAW_STD_3D - (f * f * f / 3.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn gaussian_draws_have_unit_variance() {
        let k = key(1, Stream::LidarRange, 0);
        let n = 50_000;
        let (mut s, mut s2) = (0.0, 0.0);
        for i in 0..n {
            let g = gaussian(combine(k, i));
            s += g;
            s2 += g * g;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!(mean.abs() < 0.02 && (var - 1.0).abs() < 0.03, "mean {mean} var {var}");
    }
}
