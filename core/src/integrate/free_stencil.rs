//! Dense free space in crowded regions: where many beams cross a region
//! (near the sensor), their free segments are sampled every half cell onto
//! the region's lattice (trilinear weights, so mass and centroid are kept)
//! and the sampled mass is convolved with the kernel on the lattice. The cost
//! is then set by the region's cells, not by its beams; the exact per-beam
//! integral (`free_field::add_beam`) is used wherever it is the cheaper.

use super::free_field::{clip_to_region, Beam, Regions};
use crate::geometry::BlockCoord;
use crate::kernel::SparseKernel;

/// The kernel on the lattice: offsets within `ell` and their weights.
pub(super) struct Stencil {
    /// Lattice cells of margin the offsets reach, per axis.
    radius: usize,
    /// Cells the kernel reaches, per axis.
    reach: usize,
    offsets: Vec<([i32; 3], f32)>,
}

impl Stencil {
    pub(super) fn new(kernel: &SparseKernel, res: f64) -> Stencil {
        let reach = (kernel.ell / res).ceil() as i32;
        let k = |o: [i32; 3]| kernel.value(((o[0] * o[0] + o[1] * o[1] + o[2] * o[2]) as f64).sqrt() * res);
        // Trilinear deposits read the kernel trilinearly interpolated, which on
        // average adds (res²/12)·∇²k. Where ell spans two cells or fewer that
        // costs several per cent and is taken off (the stencil one cell wider);
        // the error falls as (res/ell)², so wider kernels keep the plain stencil.
        let sharpen = reach <= 2;
        let radius = reach + i32::from(sharpen);
        let mut offsets = Vec::new();
        for z in -radius..=radius {
            for y in -radius..=radius {
                for x in -radius..=radius {
                    let o = [x, y, z];
                    let laplacian: f64 = (0..3)
                        .map(|a| {
                            let (mut p, mut m) = (o, o);
                            p[a] += 1;
                            m[a] -= 1;
                            k(p) - 2.0 * k(o) + k(m)
                        })
                        .sum();
                    let w = if sharpen { k(o) - laplacian / 12.0 } else { k(o) };
                    if w != 0.0 {
                        offsets.push((o, w as f32));
                    }
                }
            }
        }
        Stencil { radius: radius as usize, reach: reach as usize, offsets }
    }

    /// Whether `beams` crossing a region of `edge³` cells cost less here than
    /// one by one (a beam reaches about `edge·π·(ell/res)²` cells of it).
    pub(super) fn pays_off(&self, beams: usize, edge: usize) -> bool {
        let tube = std::f64::consts::PI * (self.reach as f64).powi(2);
        let exact = beams as f64 * edge as f64 * tube * EXACT_CELL_COST;
        let samples = beams as f64 * edge as f64 / sample_spacing(self.reach) * SAMPLE_COST;
        let convolve = (edge * edge * edge * self.offsets.len()) as f64 * MAC_COST;
        convolve + samples < exact
    }
}

/// Rough relative costs, not tuned by measurement: one cell of the exact
/// integral, one trilinear sample, one lattice multiply-add (a row of the
/// convolution vectorises).
const EXACT_CELL_COST: f64 = 8.0;
const SAMPLE_COST: f64 = 8.0;
const MAC_COST: f64 = 0.5;
/// Spacing of a beam's samples on the lattice, in cells: half a cell where the
/// kernel spans two cells or fewer, one cell for wider kernels (whose error
/// it barely changes: 2.8 % against 2.6 % L1 at three cells).
fn sample_spacing(reach: usize) -> f64 {
    if reach <= 2 {
        0.5
    } else {
        1.0
    }
}

/// Adds the free segments of `beams` to `values` (the region's cells) through the lattice.
pub(super) fn add_by_stencil<'b>(
    values: &mut [f32],
    region: BlockCoord,
    o: [f64; 3],
    beams: impl Iterator<Item = &'b Beam>,
    regions: &Regions,
    stencil: &Stencil,
) {
    let (edge, r) = (regions.edge as usize, stencil.radius);
    let m = edge + 2 * r;
    let res = regions.res;
    // Lattice point (i, j, k) is the centre of cell `first + (i, j, k) − r`.
    let base: [f64; 3] = std::array::from_fn(|a| (regions.first_cell(region.0[a]) - r as i32) as f64 + 0.5);
    let mut mass = vec![0f32; m * m * m];
    let step_max = res * sample_spacing(stencil.reach);
    let inv_res = 1.0 / res;
    let top = (m - 2) as f64;
    for beam in beams {
        let Some((t0, t1)) = clip_to_region(o, beam, region, regions) else { continue };
        let steps = ((t1 - t0) / step_max).ceil().max(1.0) as usize;
        let h = (t1 - t0) / steps as f64;
        // Lattice coordinates of the samples, stepped along the beam (all ≥ 0 inside the margin).
        let first: [f64; 3] = std::array::from_fn(|a| (o[a] + beam.u[a] * (t0 + 0.5 * h)) * inv_res - base[a]);
        let step: [f64; 3] = std::array::from_fn(|a| beam.u[a] * h * inv_res);
        let w = h as f32;
        for s in 0..steps {
            let g: [f64; 3] = std::array::from_fn(|a| (first[a] + step[a] * s as f64).clamp(0.0, top + 1.0));
            // Truncation is floor here: g ≥ 0.
            let i: [usize; 3] = std::array::from_fn(|a| (g[a] as usize).min(m - 2));
            let f: [f32; 3] = std::array::from_fn(|a| (g[a] - i[a] as f64) as f32);
            for (dz, wz) in [(0, 1.0 - f[2]), (1, f[2])] {
                for (dy, wy) in [(0, 1.0 - f[1]), (1, f[1])] {
                    let row = (i[2] + dz) * m * m + (i[1] + dy) * m + i[0];
                    let wzy = w * wz * wy;
                    mass[row] += wzy * (1.0 - f[0]);
                    mass[row + 1] += wzy * f[0];
                }
            }
        }
    }
    // values[c] += Σ_offsets k(offset) · mass[c + r + offset], a whole row at a time.
    for &([ox, oy, oz], k) in &stencil.offsets {
        for z in 0..edge {
            let mz = (z as i32 + r as i32 + oz) as usize;
            for y in 0..edge {
                let my = (y as i32 + r as i32 + oy) as usize;
                let from = mz * m * m + my * m + (r as i32 + ox) as usize;
                let src = &mass[from..from + edge];
                let dst = &mut values[z * edge * edge + y * edge..][..edge];
                for (d, &s) in dst.iter_mut().zip(src) {
                    *d += k * s;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::free_field::{add_beam, Beam, Regions};
    use super::super::line_kernel::LineKernel;
    use super::*;
    use crate::geometry::Geometry;

    /// A fan of `count` beams from `o` through region (0, 0, 0), as a LiDAR's near field.
    fn fan(count: usize, o: [f64; 3]) -> Vec<Beam> {
        let aim = [0.4 - o[0], 0.4 - o[1], 0.4 - o[2]];
        let (az0, el0) = (aim[1].atan2(aim[0]), aim[2].atan2(aim[0].hypot(aim[1])));
        (0..count)
            .map(|i| {
                let (az, el) =
                    (az0 - 0.3 + (i / 17) as f64 * 0.6 / (count / 17) as f64, el0 - 0.15 + (i % 17) as f64 * 0.018);
                Beam { u: [az.cos() * el.cos(), az.sin() * el.cos(), el.sin()], len: 6.0 }
            })
            .collect()
    }

    #[test]
    fn the_lattice_path_matches_the_exact_one_in_a_crowded_region() {
        for (res, ell, o) in
            [(0.1, 0.2, [-2.0, -0.3, 0.02]), (0.1, 0.3, [-2.0, -0.3, 0.02]), (0.1, 0.2, [0.05, -0.3, 0.02])]
        {
            let geometry = Geometry::new(res, 3).unwrap();
            let kernel = SparseKernel { sf2: 1.0, ell };
            let regions = Regions::new(&geometry, ell);
            let region = BlockCoord([0, 0, 0]);
            let beams = fan(400, o);
            let edge = regions.edge as usize;
            let mut exact = vec![0f32; edge * edge * edge];
            let line = LineKernel::new(&kernel);
            for b in &beams {
                add_beam(&mut exact, region, o, b, &regions, &line);
            }
            let stencil = Stencil::new(&kernel, res);
            assert!(stencil.pays_off(beams.len(), edge) && !stencil.pays_off(1, edge));
            let mut lattice = vec![0f32; edge * edge * edge];
            add_by_stencil(&mut lattice, region, o, beams.iter(), &regions, &stencil);
            let peak = exact.iter().cloned().fold(0.0, f32::max);
            let total: f64 = exact.iter().map(|&v| v as f64).sum();
            let worst = exact.iter().zip(&lattice).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
            let diff: f64 = exact.iter().zip(&lattice).map(|(a, b)| (a - b).abs() as f64).sum();
            assert!(peak > 1.0);
            assert!(worst < 0.06 * peak, "worst {worst} of {peak}");
            assert!(diff < 0.04 * total, "L1 {diff} of {total}");
        }
    }
}
