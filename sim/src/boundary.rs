//! Finding, for each observed point of a sensor image (LiDAR range image or
//! camera image), the nearest observed point of another class and of opposite
//! traversability within the boundary width: where a network's errors gather.

use rayon::prelude::*;

use super::classes::SurfaceTruth;

/// A sensor image of observations: `cells[row * cols + col]` indexes `points`.
pub(crate) struct ObservedImage<'a> {
    pub rows: usize,
    pub cols: usize,
    /// Columns wrap around (a spinning LiDAR's azimuth).
    pub wrap_cols: bool,
    pub cells: &'a [Option<u32>],
    pub points: &'a [[f64; 3]],
    pub truths: &'a [SurfaceTruth],
    /// Where each observation sits: (row, col).
    pub positions: &'a [(u32, u32)],
}

/// Directions of the probe star and the fractions of the radius probed.
const DIRECTIONS: usize = 16;
const FRACTIONS: [f64; 3] = [0.34, 0.67, 1.0];
/// Largest search radius in pixels (rows or columns).
pub(crate) const MAX_RADIUS: usize = 24;

/// The probe offsets for every radius (rows, cols) up to [`MAX_RADIUS`]: the 8
/// neighbours plus a star of [`DIRECTIONS`] rays at [`FRACTIONS`] of the radius.
struct ProbePatterns {
    offsets: Vec<Vec<(i16, i16)>>,
}

impl ProbePatterns {
    fn new() -> Self {
        let mut offsets = Vec::with_capacity(MAX_RADIUS * MAX_RADIUS);
        for kr in 1..=MAX_RADIUS {
            for kc in 1..=MAX_RADIUS {
                let mut pattern: Vec<(i16, i16)> =
                    (-1..=1).flat_map(|r| (-1..=1).map(move |c| (r, c))).filter(|&o| o != (0, 0)).collect();
                for f in FRACTIONS {
                    for k in 0..DIRECTIONS {
                        let a = std::f64::consts::TAU * k as f64 / DIRECTIONS as f64;
                        let o = ((f * kr as f64 * a.sin()).round() as i16, (f * kc as f64 * a.cos()).round() as i16);
                        if !pattern.contains(&o) {
                            pattern.push(o);
                        }
                    }
                }
                offsets.push(pattern);
            }
        }
        ProbePatterns { offsets }
    }

    fn shared() -> &'static ProbePatterns {
        static PATTERNS: std::sync::OnceLock<ProbePatterns> = std::sync::OnceLock::new();
        PATTERNS.get_or_init(ProbePatterns::new)
    }

    fn get(&self, kr: usize, kc: usize) -> &[(i16, i16)] {
        &self.offsets[(kr - 1) * MAX_RADIUS + (kc - 1)]
    }
}

impl ObservedImage<'_> {
    /// For every observation: (nearest other class and its distance, distance to
    /// the nearest opposite traversability), both within `width`. `radius(i)`
    /// gives the search radius in (rows, cols) for observation `i`, the pixels
    /// `width` spans at its range (capped at [`MAX_RADIUS`]); the search probes
    /// the 8 neighbours and a 16-direction star out to that radius.
    #[allow(clippy::type_complexity)]
    pub(crate) fn neighbours(
        &self,
        width: f64,
        radius: impl Fn(usize) -> (usize, usize) + Sync,
    ) -> Vec<(Option<(u32, f64)>, Option<f64>)> {
        if width <= 0.0 {
            return vec![(None, None); self.points.len()];
        }
        let patterns = ProbePatterns::shared();
        (0..self.points.len())
            .into_par_iter()
            .with_min_len(512)
            .map(|i| {
                let (row, col) = self.positions[i];
                let (kr, kc) = radius(i);
                let (kr, kc) = (kr.clamp(1, MAX_RADIUS), kc.clamp(1, MAX_RADIUS));
                let mut best_class: Option<(u32, f64)> = None;
                let mut best_trav: Option<f64> = None;
                let mut probe = |dr: i64, dc: i64| {
                    let Some(j) = self.cell(row as i64 + dr, col as i64 + dc) else {
                        return;
                    };
                    let (a, b) = (&self.truths[i], &self.truths[j]);
                    if a.class == b.class && a.traversable == b.traversable {
                        return;
                    }
                    let d = distance(self.points[i], self.points[j]);
                    if d > width {
                        return;
                    }
                    if a.class != b.class && best_class.is_none_or(|(_, bd)| d < bd) {
                        best_class = Some((b.class, d));
                    }
                    if a.traversable != b.traversable && best_trav.is_none_or(|bd| d < bd) {
                        best_trav = Some(d);
                    }
                };
                for &(dr, dc) in patterns.get(kr, kc) {
                    probe(dr as i64, dc as i64);
                }
                (best_class, best_trav)
            })
            .collect()
    }

    fn cell(&self, row: i64, col: i64) -> Option<usize> {
        if row < 0 || row >= self.rows as i64 {
            return None;
        }
        let col = if self.wrap_cols {
            col.rem_euclid(self.cols as i64)
        } else if col < 0 || col >= self.cols as i64 {
            return None;
        } else {
            col
        };
        self.cells[row as usize * self.cols + col as usize].map(|j| j as usize)
    }
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}
