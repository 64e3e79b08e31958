//! Ray marching of the terrain height field.
//!
//! A coarse grid stores, per 1 m cell, an upper bound of the terrain height and
//! of its slope (Lipschitz constant). A ray skips cells it passes above; inside
//! a cell it advances by the largest step that cannot cross the surface given
//! the cell's slope bound (sphere tracing for height fields), and once it has
//! crossed it the crossing is refined by regula falsi to well under a micrometre.

use rayon::prelude::*;

use super::grid::GridGeometry;
use super::terrain::Terrain;

/// Cell size of the bound grid (m) and lattice points per cell edge used to build it.
const CELL: f64 = 1.0;
const SAMPLES_PER_CELL: usize = 4;
/// Smallest march step (m): a surface can only be missed where the ray enters and
/// leaves it again within this distance, i.e. at extreme grazing angles.
const MIN_STEP: f64 = 0.02;

pub(crate) struct TerrainTracer {
    geometry: GridGeometry,
    max_height: Vec<f64>,
    lipschitz: Vec<f64>,
    global_max_height: f64,
}

impl TerrainTracer {
    /// Bounds the terrain over `[min, max]`; rays are not traced outside it.
    pub(crate) fn build(terrain: &Terrain, min: [f64; 2], max: [f64; 2]) -> Self {
        let geometry = GridGeometry::covering(min, max, CELL);
        let s = CELL / SAMPLES_PER_CELL as f64;
        let (lx, ly) = (geometry.nx * SAMPLES_PER_CELL + 1, geometry.ny * SAMPLES_PER_CELL + 1);
        let heights: Vec<f64> = (0..ly)
            .into_par_iter()
            .flat_map_iter(|j| {
                let y = geometry.min[1] + j as f64 * s;
                (0..lx).map(move |i| terrain.height(geometry.min[0] + i as f64 * s, y))
            })
            .collect();
        let at = |i: usize, j: usize| heights[j * lx + i];
        let cells = geometry.nx * geometry.ny;
        let mut max_height = vec![0.0; cells];
        let mut lipschitz = vec![0.0; cells];
        for cy in 0..geometry.ny {
            for cx in 0..geometry.nx {
                // The cell's lattice points plus one ring, so slopes at the border count.
                let i0 = (cx * SAMPLES_PER_CELL).saturating_sub(1);
                let j0 = (cy * SAMPLES_PER_CELL).saturating_sub(1);
                let i1 = ((cx + 1) * SAMPLES_PER_CELL + 1).min(lx - 1);
                let j1 = ((cy + 1) * SAMPLES_PER_CELL + 1).min(ly - 1);
                let (mut h_max, mut g_max) = (f64::NEG_INFINITY, 0.0f64);
                for j in j0..=j1 {
                    for i in i0..=i1 {
                        h_max = h_max.max(at(i, j));
                        let gx = if i < i1 { (at(i + 1, j) - at(i, j)) / s } else { 0.0 };
                        let gy = if j < j1 { (at(i, j + 1) - at(i, j)) / s } else { 0.0 };
                        g_max = g_max.max((gx * gx + gy * gy).sqrt());
                    }
                }
                // Margins: lattice differences underestimate the steepest slope, and
                // the surface may peak between lattice points.
                let l = 1.3 * g_max + 0.02;
                let c = cy * geometry.nx + cx;
                lipschitz[c] = l;
                max_height[c] = h_max + l * s + 0.005;
            }
        }
        let global_max_height = max_height.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        TerrainTracer { geometry, max_height, lipschitz, global_max_height }
    }

    /// The first `t ∈ (0, t_max]` where `o + t·d` meets the terrain (`d` unit).
    pub(crate) fn trace(&self, terrain: &Terrain, o: [f64; 3], d: [f64; 3], t_max: f64) -> Option<f64> {
        let mut t_max = t_max;
        if d[2] > 0.0 {
            if o[2] >= self.global_max_height {
                return None;
            }
            t_max = t_max.min((self.global_max_height - o[2]) / d[2]);
        }
        let gap = |t: f64| o[2] + t * d[2] - terrain.height(o[0] + t * d[0], o[1] + t * d[1]);
        let dxy = (d[0] * d[0] + d[1] * d[1]).sqrt();
        // The last point known above the surface, carried across cells for refinement.
        let mut above: Option<(f64, f64)> = None;
        let mut hit = None;
        self.geometry.traverse(o, d, t_max, |cell, t_in, t_out| {
            let z_low = (o[2] + t_in * d[2]).min(o[2] + t_out * d[2]);
            if z_low > self.max_height[cell] {
                above = None;
                return true;
            }
            let (mut t, mut g) = match above {
                Some((ta, ga)) if ta == t_in => (ta, ga),
                _ => (t_in, gap(t_in)),
            };
            if g <= 0.0 {
                if let Some((ta, ga)) = above {
                    hit = Some(refine(&gap, ta, ga, t, g));
                }
                // Otherwise the ray starts inside the ground: no visible surface.
                return false;
            }
            let closing = self.lipschitz[cell] * dxy - d[2];
            while closing > 0.0 && t < t_out {
                let t_next = (t + (g / closing).max(MIN_STEP)).min(t_out);
                let g_next = gap(t_next);
                if g_next <= 0.0 {
                    hit = Some(refine(&gap, t, g, t_next, g_next));
                    return false;
                }
                t = t_next;
                g = g_next;
            }
            above = if t == t_out { Some((t, g)) } else { None };
            true
        });
        hit
    }
}

/// The root of `gap` in `[a, b]` with `gap(a) > 0 >= gap(b)` (Illinois regula falsi).
fn refine(gap: &impl Fn(f64) -> f64, mut a: f64, mut ga: f64, mut b: f64, mut gb: f64) -> f64 {
    let mut side = 0i8;
    for _ in 0..60 {
        if b - a < 1e-10 {
            break;
        }
        let t = (a * gb - b * ga) / (gb - ga);
        let t = if t > a && t < b { t } else { 0.5 * (a + b) };
        let g = gap(t);
        if g.abs() < 1e-10 {
            return t;
        }
        if g > 0.0 {
            a = t;
            ga = g;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        } else {
            b = t;
            gb = g;
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::Bump;

    fn terrain() -> Terrain {
        Terrain {
            relief_key: 9,
            relief_amplitude: 0.04,
            bumps: vec![Bump { x: -5.0, y: 12.0, radius: 2.0, amplitude: 0.3 }],
            ..crate::terrain::tests::flat_with_hill()
        }
    }

    #[test]
    fn traced_hits_lie_on_the_surface_and_match_brute_force_marching() {
        let t = terrain();
        let tracer = TerrainTracer::build(&t, [-40.0, -40.0], [40.0, 40.0]);
        let mut hits = 0;
        for k in 0..400 {
            let az = k as f64 * 0.0157 * 4.0;
            let el = -0.02 - 0.5 * ((k * 7) % 40) as f64 / 40.0;
            let d = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
            let o = [-2.0, 9.0, 1.2];
            let traced = tracer.trace(&t, o, d, 35.0);
            // Brute force: 1 mm steps.
            let mut brute = None;
            let mut s = 0.0;
            while s < 35.0 {
                let p = [o[0] + s * d[0], o[1] + s * d[1], o[2] + s * d[2]];
                if p[2] <= t.height(p[0], p[1]) {
                    brute = Some(s);
                    break;
                }
                s += 0.001;
            }
            match (traced, brute) {
                (Some(a), Some(b)) => {
                    hits += 1;
                    assert!((a - b).abs() < 0.002, "ray {k}: traced {a}, brute {b}");
                    let p = [o[0] + a * d[0], o[1] + a * d[1], o[2] + a * d[2]];
                    assert!((p[2] - t.height(p[0], p[1])).abs() < 1e-7);
                }
                (None, None) => {}
                other => panic!("ray {k}: {other:?}"),
            }
        }
        assert!(hits > 300);
    }
}
