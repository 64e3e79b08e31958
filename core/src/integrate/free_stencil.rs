//! Dense free space in crowded regions: where many beams cross a region
//! (near the sensor), each beam's piece inside a region's cells leaves its
//! mass on that region's lattice points (`core_mass`: Joseph's deposit, one
//! sample per lattice plane split bilinearly, or trilinear samples every
//! half cell for kernels two cells wide or less; mass and centroid are kept),
//! and a region's field is the kernel convolved with the mass of it and its
//! neighbours (`add_by_stencil`). A beam is deposited once, and the cost is
//! set by the regions' cells, not by their beams; the exact per-beam integral
//! (`free_field::add_beam`) is used wherever it is the cheaper.

use super::free_field::{clip_to_cells, Beam, Regions};
use crate::geometry::BlockCoord;
use crate::kernel::SparseKernel;

/// The kernel on the lattice, as lines along x: for each (y, z) offset
/// within reach, the nonzero weights of consecutive x offsets. Lines with
/// the same weights (the kernel is radial) form a class, convolved once.
pub(super) struct Stencil {
    /// Cells per region axis.
    edge: usize,
    /// Largest offset with a weight, per axis: the lattice's margin.
    radius: usize,
    /// Cells the kernel reaches, per axis.
    reach: usize,
    /// Whether the stencil takes off the trilinear deposit's smoothing.
    sharpen: bool,
    classes: Vec<LineClass>,
    /// The shifts of the regions whose cells' mass a region's lattice gathers.
    near: Vec<[i32; 3]>,
}

/// The (y, z) offsets of lines that share their x weights, which start at x offset `first`.
struct LineClass {
    lines: Vec<[i32; 2]>,
    first: i32,
    weights: Vec<f32>,
}

impl Stencil {
    pub(super) fn new(kernel: &SparseKernel, regions: &Regions) -> Stencil {
        let (res, edge) = (regions.res, regions.edge as usize);
        let reach = (kernel.ell / res).ceil() as i32;
        let k = |o: [i32; 3]| kernel.value(((o[0] * o[0] + o[1] * o[1] + o[2] * o[2]) as f64).sqrt() * res);
        // Interpolated deposits read the kernel interpolated, which on average
        // adds (res²/12)·∂²k along each interpolated axis. Where ell spans two
        // cells or fewer that costs several per cent: those kernels get
        // trilinear deposits (isotropic) and a stencil one cell wider that
        // takes (res²/12)·∇²k off. The error falls as (res/ell)², so wider
        // kernels keep the plain stencil with Joseph's deposit (see `core_mass`).
        let sharpen = reach <= 2;
        let span = reach + i32::from(sharpen);
        let weight = |o: [i32; 3]| -> f32 {
            let laplacian: f64 = (0..3)
                .map(|a| {
                    let (mut p, mut m) = (o, o);
                    p[a] += 1;
                    m[a] -= 1;
                    k(p) - 2.0 * k(o) + k(m)
                })
                .sum();
            (if sharpen { k(o) - laplacian / 12.0 } else { k(o) }) as f32
        };
        let (mut classes, mut radius): (Vec<LineClass>, i32) = (Vec::new(), 0);
        for z in -span..=span {
            for y in -span..=span {
                let xs: Vec<i32> = (-span..=span).filter(|&x| weight([x, y, z]) != 0.0).collect();
                let (Some(&first), Some(&last)) = (xs.first(), xs.last()) else { continue };
                radius = radius.max(y.abs()).max(z.abs()).max(first.abs()).max(last.abs());
                let weights: Vec<f32> = (first..=last).map(|x| weight([x, y, z])).collect();
                match classes.iter_mut().find(|c| c.first == first && c.weights == weights) {
                    Some(class) => class.lines.push([y, z]),
                    None => classes.push(LineClass { lines: vec![[y, z]], first, weights }),
                }
            }
        }
        // A region's own cells and those within `radius + 1` points; as
        // `radius + 1 ≥ ell / res`, also every region whose cells a beam
        // passing within `ell` of the region's cells can cross.
        let k = (radius as usize + 1).div_ceil(edge) as i32;
        let near = (-k..=k).flat_map(|z| (-k..=k).flat_map(move |y| (-k..=k).map(move |x| [x, y, z]))).collect();
        Stencil { edge, radius: radius as usize, reach: reach as usize, sharpen, classes, near }
    }

    /// The shifts of the regions whose cells' mass a region's lattice
    /// gathers, which are also every region a beam near the region passes.
    pub(super) fn neighbourhood(&self) -> &[[i32; 3]] {
        &self.near
    }

    /// Whether `beams` crossing a region cost less here than one by one (a
    /// beam reaches about `edge·π·(ell/res)²` cells of it).
    pub(super) fn pays_off(&self, beams: usize) -> bool {
        let edge = self.edge;
        let tube = std::f64::consts::PI * (self.reach as f64).powi(2);
        let exact = beams as f64 * edge as f64 * tube * EXACT_CELL_COST;
        let samples = beams as f64 * edge as f64 * self.sample_cost();
        let lines: usize = self.classes.iter().map(|c| c.lines.len()).sum();
        let taps: usize = self.classes.iter().map(|c| c.weights.len()).sum();
        let convolve = (edge * edge * edge * (lines + taps)) as f64 * MAC_COST;
        convolve + samples < exact
    }

    /// The deposit's cost per cell of beam: two trilinear samples (eight
    /// weights each) for a sharpened stencil, else about one plane's four.
    fn sample_cost(&self) -> f64 {
        if self.sharpen {
            2.0 * 8.0 * WEIGHT_COST
        } else {
            4.0 * WEIGHT_COST
        }
    }
}

/// Lattice points per axis of a region's core mass: its cells and one point
/// of spill on either side.
fn core_points(edge: usize) -> usize {
    edge + 2
}

/// Rough relative costs, not tuned by measurement: one cell of the exact
/// integral, one deposited weight, one lattice multiply-add (a row of the
/// convolution vectorises).
const EXACT_CELL_COST: f64 = 8.0;
const WEIGHT_COST: f64 = 1.0;
const MAC_COST: f64 = 0.5;

/// The mass the free segments of `beams` leave on the lattice points of
/// `region`'s own cells: each beam's piece inside those cells, so a beam is
/// deposited once however many regions' kernels reach it. Point `i` per axis
/// is the centre of cell `first + i − 1`: one point of spill on either side.
pub(super) fn core_mass<'b>(
    region: BlockCoord,
    o: [f64; 3],
    beams: impl Iterator<Item = &'b Beam>,
    regions: &Regions,
    stencil: &Stencil,
) -> Vec<f32> {
    let n = core_points(regions.edge as usize);
    let res = regions.res;
    let inv_res = 1.0 / res;
    let base: [f64; 3] = std::array::from_fn(|a| (regions.first_cell(region.0[a]) - 1) as f64 + 0.5);
    let mut mass = vec![0f32; n * n * n];
    for beam in beams {
        let Some((t0, t1)) = clip_to_cells(o, beam, region, regions) else { continue };
        let at = |t: f64| -> [f64; 3] { std::array::from_fn(|a| (o[a] + beam.u[a] * t) * inv_res - base[a]) };
        if stencil.sharpen {
            deposit_trilinear(&mut mass, n, at(t0), at(t1), (t1 - t0) * inv_res, res);
        } else {
            deposit_on_planes(&mut mass, n, at(t0), at(t1), beam, res);
        }
    }
    mass
}

/// Adds to `values` (the region's cells) the kernel convolved with the mass
/// around `region`: its own core mass and its neighbours' (`mass_of`, `None`
/// where a region has none), gathered onto a lattice `radius` points wider.
pub(super) fn add_by_stencil<'m>(
    values: &mut [f32],
    region: BlockCoord,
    mass_of: impl Fn(BlockCoord) -> Option<&'m [f32]>,
    regions: &Regions,
    stencil: &Stencil,
) {
    let (edge, r) = (regions.edge as usize, stencil.radius);
    let (m, n) = (edge + 2 * r, core_points(edge));
    let mut lattice = vec![0f32; m * m * m];
    // Neighbour `d` has core point `i` at lattice point `i − 1 + d·edge + r` per axis.
    for &d in stencil.neighbourhood() {
        let Some(mass) = mass_of(shifted(region, d)) else { continue };
        let shift: [i64; 3] = std::array::from_fn(|a| d[a] as i64 * edge as i64 + r as i64 - 1);
        let span: [(usize, usize); 3] = std::array::from_fn(|a| {
            let lo = (-shift[a]).clamp(0, n as i64) as usize;
            let hi = (m as i64 - shift[a]).clamp(0, n as i64) as usize;
            (lo, hi)
        });
        if (0..3).any(|a| span[a].0 >= span[a].1) {
            continue;
        }
        let (x0, x1) = span[0];
        for z in span[2].0..span[2].1 {
            for y in span[1].0..span[1].1 {
                let from = z * n * n + y * n;
                let to = (z as i64 + shift[2]) as usize * m * m + (y as i64 + shift[1]) as usize * m;
                let to = to + (x0 as i64 + shift[0]) as usize;
                let dst = &mut lattice[to..to + (x1 - x0)];
                for (l, &v) in dst.iter_mut().zip(&mass[from + x0..from + x1]) {
                    *l += v;
                }
            }
        }
    }
    convolve(values, &lattice, edge, r, m, stencil);
}

pub(super) fn shifted(region: BlockCoord, d: [i32; 3]) -> BlockCoord {
    BlockCoord(std::array::from_fn(|a| region.0[a] + d[a]))
}

/// Samples every half cell of the piece from lattice point `p0` to `p1`
/// (`cells` long), each split over its eight lattice neighbours.
fn deposit_trilinear(mass: &mut [f32], m: usize, p0: [f64; 3], p1: [f64; 3], cells: f64, res: f64) {
    let steps = (cells / 0.5).ceil().max(1.0) as usize;
    let w = (cells * res / steps as f64) as f32;
    let step: [f64; 3] = std::array::from_fn(|a| (p1[a] - p0[a]) / steps as f64);
    let top = (m - 1) as f64;
    for s in 0..steps {
        let g: [f64; 3] = std::array::from_fn(|a| (p0[a] + step[a] * (s as f64 + 0.5)).clamp(0.0, top));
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

/// Joseph's deposit: one sample where the piece from lattice point `p0` to
/// `p1` crosses each lattice plane across its dominant axis (the nearest
/// plane's share of it at the piece's ends), split bilinearly over the other
/// two axes: four weights a sample, and samples at most a cell apart on that axis.
fn deposit_on_planes(mass: &mut [f32], n: usize, p0: [f64; 3], p1: [f64; 3], beam: &Beam, res: f64) {
    let u = beam.u;
    let (ax, ay, az) = (u[0].abs(), u[1].abs(), u[2].abs());
    let a = if ax >= ay && ax >= az {
        0
    } else if ay >= az {
        1
    } else {
        2
    };
    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
    let (lo, hi) = if p0[a] <= p1[a] { (p0, p1) } else { (p1, p0) };
    // Beam per unit of the dominant axis, and the other axes' slopes against it.
    let metres = (res * beam.inv[a].abs()) as f32;
    let (sb, sc) = ((u[b] * beam.inv[a]) as f32, (u[c] * beam.inv[a]) as f32);
    let (sa, sb_, sc_) = ([1, n, n * n][a], [1, n, n * n][b], [1, n, n * n][c]);
    let top = (n - 1) as f32;
    // Lattice coordinates are below 2^7 here, so f32 keeps them to 1e-5 cells.
    let (lo_a, lo_b, lo_c) = (lo[a] as f32, lo[b] as f32, lo[c] as f32);
    let hi_a = hi[a] as f32;
    // Truncation is floor: the piece lies inside the lattice (x ≥ 0.5).
    let plane = |x: f32| ((x + 0.5).max(0.0) as usize).min(n - 1);
    let (first, last) = (plane(lo_a), plane(hi_a));
    // Plane `p`'s sample, `mid` past `lo` on the dominant axis, clamped into the lattice.
    let at = |p: usize, mid: f32| (p * sa, [lo_b + mid * sb, lo_c + mid * sc].map(|g| g.max(0.0).min(top)));
    let put = |mass: &mut [f32], (base, g): (usize, [f32; 2]), len: f32| {
        deposit_bilinear(mass, base, g, len * metres, [sb_, sc_], n - 2)
    };
    if first == last {
        put(mass, at(first, 0.5 * (hi_a - lo_a)), hi_a - lo_a);
        return;
    }
    // The end planes get their share of the piece; between them, whole planes.
    let first_end = first as f32 + 0.5;
    put(mass, at(first, 0.5 * (first_end - lo_a)), first_end - lo_a);
    let mut g = [lo_b + (first as f32 + 1.0 - lo_a) * sb, lo_c + (first as f32 + 1.0 - lo_a) * sc];
    for p in first + 1..last {
        put(mass, (p * sa, g.map(|v| v.max(0.0).min(top))), 1.0);
        g = [g[0] + sb, g[1] + sc];
    }
    let last_start = last as f32 - 0.5;
    put(mass, at(last, 0.5 * (last_start + hi_a) - lo_a), hi_a - last_start);
}

/// Adds `w` at lattice coordinates `g` of two axes (strides `stride`, at
/// most `max` as a floor) of the plane starting at `base`, split bilinearly.
#[inline(always)]
fn deposit_bilinear(mass: &mut [f32], base: usize, g: [f32; 2], w: f32, stride: [usize; 2], max: usize) {
    // An i32 truncation is a single instruction where a usize one is several.
    let i = g.map(|v| (v as i32).min(max as i32) as usize);
    let f = [g[0] - i[0] as f32, g[1] - i[1] as f32];
    let at = base + i[0] * stride[0] + i[1] * stride[1];
    let (w0, w1) = (w * (1.0 - f[0]), w * f[0]);
    mass[at] += w0 * (1.0 - f[1]);
    mass[at + stride[0]] += w1 * (1.0 - f[1]);
    mass[at + stride[1]] += w0 * f[1];
    mass[at + stride[0] + stride[1]] += w1 * f[1];
}

/// Columns of the convolution done at once: a region's edge is a multiple
/// of 16 cells (`free_field::REGION_EDGE`).
const LANES: usize = 16;

/// `values[c] += Σ_offsets k(offset) · lattice[c + r + offset]`, from the
/// mass side: each lattice row with mass is convolved along x once per class
/// (16 columns in registers) and added to the output rows the class's lines
/// carry it to. Most lattice rows of a region hold no mass, and cost one test.
fn convolve(values: &mut [f32], lattice: &[f32], edge: usize, r: usize, m: usize, stencil: &Stencil) {
    let (edge_i, r_i) = (edge as i32, r as i32);
    let rows = (0..m).flat_map(|z| (0..m).map(move |y| (z as i32 - r_i, y as i32 - r_i)));
    for ((lz, ly), row) in rows.zip(lattice.chunks_exact(m)) {
        // Mass is never negative, so a row's bits OR to zero only where it is all +0.
        if row.iter().fold(0u32, |bits, v| bits | v.to_bits()) == 0 {
            continue;
        }
        for class in &stencil.classes {
            let from = (class.first + r_i) as usize;
            for x0 in (0..edge).step_by(LANES) {
                let mut acc = [0f32; LANES];
                for (j, &k) in (from..).zip(&class.weights) {
                    let s: &[f32; LANES] = row[x0 + j..][..LANES].try_into().expect("LANES values");
                    for (a, &v) in acc.iter_mut().zip(s) {
                        *a += k * v;
                    }
                }
                for &[oy, oz] in &class.lines {
                    let (z, y) = (lz - oz, ly - oy);
                    if (0..edge_i).contains(&z) && (0..edge_i).contains(&y) {
                        let out = &mut values[(z as usize * edge + y as usize) * edge + x0..][..LANES];
                        for (o, &a) in out.iter_mut().zip(&acc) {
                            *o += a;
                        }
                    }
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
                Beam::new([az.cos() * el.cos(), az.sin() * el.cos(), el.sin()], 6.0)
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
            let stencil = Stencil::new(&kernel, &regions);
            assert!(stencil.pays_off(beams.len()) && !stencil.pays_off(1));
            let mut lattice = vec![0f32; edge * edge * edge];
            let masses: std::collections::HashMap<[i32; 3], Vec<f32>> = stencil
                .neighbourhood()
                .iter()
                .map(|&d| (d, core_mass(shifted(region, d), o, beams.iter(), &regions, &stencil)))
                .collect();
            add_by_stencil(&mut lattice, region, |c| masses.get(&c.0).map(|m| &m[..]), &regions, &stencil);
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
