//! Dense free space: every beam's free segment, integrated against the kernel,
//! for every cell within its reach (`free_space: dense`). A beam's free
//! segment runs from the sensor to `ell` short of its return, where the
//! kernel would reach the return's own cell.
//!
//! A scan's beams are cut into (region, beam) pairs, a region being a cube of
//! 16 cells a side (whole blocks; fewer, longer pieces per beam than blocks): the
//! part of a beam that can reach a region is the segment clipped to the
//! region's cell-centre box grown by `ell`. Pairs are grouped by region and
//! each region sums its beams in beam order on one task, so the field is
//! bit-identical for any thread count.
//! The field is computed once per scan and added, scaled, to every layer that
//! asks for it (occupancy's free channel, the semantic free class).

use rayon::prelude::*;

use super::free_stencil::{add_by_stencil, Stencil};
use super::line_kernel::LineKernel;
use crate::geometry::{floor_i64, BlockCoord, BlockKey, Geometry};
use crate::grid::LayerGrid;
use crate::kernel::SparseKernel;

/// Beams per parallel task when cutting beams into pairs.
const CHUNK: usize = 512;

/// One scan's free evidence: per block with any, `∫ k` over its cells, in metres of beam.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FreeField {
    /// Blocks in ascending key order, each with its cells in the grid's cell order.
    pub blocks: Vec<(BlockKey, Vec<f32>)>,
    /// (block, beam) pairs evaluated.
    pub pairs: usize,
}

/// A (block, beam) pair as one sortable word: the block key above the beam number.
type PairWord = u128;

fn pair_word(key: BlockKey, beam: u32) -> PairWord {
    (key.0 as u128) << 32 | beam as u128
}

fn pair_of(word: PairWord) -> (BlockKey, u32) {
    (BlockKey((word >> 32) as u64), word as u32)
}

/// A beam from the scan's origin: direction and length.
#[derive(Clone, Copy)]
pub(super) struct Beam {
    pub(super) u: [f64; 3],
    pub(super) len: f64,
}

/// The lattice of regions: cubes of `edge` cells, region `r` spanning cells
/// `r·edge + offset .. (r + 1)·edge + offset` per axis, `blocks` blocks per axis.
#[derive(Clone, Copy)]
pub(super) struct Regions {
    pub(super) edge: i32,
    offset: i32,
    blocks: i32,
    pub(super) res: f64,
    ell: f64,
}

/// Region edge the pieces aim for, in cells.
const REGION_EDGE: i32 = 16;

impl Regions {
    pub(super) fn new(geometry: &Geometry, ell: f64) -> Regions {
        let n = geometry.cells_per_axis();
        let blocks = (REGION_EDGE / n).max(1);
        Regions { edge: n * blocks, offset: -n / 2, blocks, res: geometry.resolution(), ell }
    }

    pub(super) fn first_cell(&self, r: i32) -> i32 {
        r * self.edge + self.offset
    }

    /// Region `r`'s cell centres on one axis, grown by `ell`.
    fn slab(&self, r: i32) -> (f64, f64) {
        let first = self.first_cell(r) as f64;
        ((first + 0.5) * self.res - self.ell, (first + self.edge as f64 - 0.5) * self.res + self.ell)
    }

    /// Regions whose grown slab may meet `[lo, hi]` on one axis.
    fn range(&self, lo: f64, hi: f64) -> (i32, i32) {
        let of = |x: f64| floor_i64(((x / self.res) - self.offset as f64) / self.edge as f64) as i32;
        (of(lo - self.ell) - 1, of(hi + self.ell) + 1)
    }
}

impl FreeField {
    /// The field of the beams from `origin` to each of `returns`.
    pub fn new(origin: [f32; 3], returns: &[[f32; 3]], geometry: &Geometry, kernel: &SparseKernel) -> FreeField {
        let o = origin.map(f64::from);
        let regions = Regions::new(geometry, kernel.ell);
        let beams: Vec<Beam> = returns
            .par_iter()
            .map(|e| {
                let d: [f64; 3] = std::array::from_fn(|a| e[a] as f64 - o[a]);
                let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                let free = len - kernel.ell;
                Beam { u: d.map(|v| if free > 0.0 { v / len } else { 0.0 }), len: free.max(0.0) }
            })
            .collect();
        let mut pairs: Vec<PairWord> = beams
            .par_chunks(CHUNK)
            .enumerate()
            .flat_map_iter(|(c, chunk)| {
                let mut out = Vec::new();
                for (j, beam) in chunk.iter().enumerate() {
                    regions_of_beam(o, beam, (c * CHUNK + j) as u32, &regions, &mut out);
                }
                out
            })
            .collect();
        pairs.par_sort_unstable();
        let starts: Vec<usize> = (0..pairs.len())
            .filter(|&i| i == 0 || pair_of(pairs[i]).0 != pair_of(pairs[i - 1]).0)
            .chain([pairs.len()])
            .collect();
        let line = LineKernel::new(kernel);
        let stencil = Stencil::new(kernel, geometry.resolution());
        let edge = regions.edge as usize;
        let mut blocks: Vec<(BlockKey, Vec<f32>)> = starts
            .par_windows(2)
            .flat_map_iter(|w| {
                let region = pair_of(pairs[w[0]]).0.coord();
                let mut values = vec![0f32; edge * edge * edge];
                let run = &pairs[w[0]..w[1]];
                let beams_of_run = run.iter().map(|&word| &beams[pair_of(word).1 as usize]);
                if stencil.pays_off(run.len(), edge) {
                    add_by_stencil(&mut values, region, o, beams_of_run, &regions, &stencil);
                } else {
                    for beam in beams_of_run {
                        add_beam(&mut values, region, o, beam, &regions, &line);
                    }
                }
                blocks_of_region(region, &values, &regions, geometry)
            })
            .collect();
        blocks.par_sort_unstable_by_key(|b| b.0);
        FreeField { blocks, pairs: pairs.len() }
    }

    pub fn is_empty(&self) -> bool {
        self.blocks.is_empty()
    }

    /// The blocks with evidence, ascending.
    pub fn keys(&self) -> impl Iterator<Item = BlockKey> + '_ {
        self.blocks.iter().map(|b| b.0)
    }

    /// Adds `value ×` the field to `channel` of `grid`, allocating the blocks
    /// it lacks in key order.
    pub fn add_to(&self, grid: &mut LayerGrid, channel: usize, value: f32) {
        if self.is_empty() {
            return;
        }
        let slots: Vec<(u32, u32)> = self.keys().map(|k| (grid.slot_or_insert(k), channel as u32)).collect();
        let planes = grid.planes_mut(&slots);
        planes.into_par_iter().zip(&self.blocks).for_each(|(plane, (_, field))| {
            for (s, &f) in plane.iter_mut().zip(field) {
                *s += value * f;
            }
        });
    }
}

/// Pairs of beam number `beam` with every region it can reach: those whose
/// grown boxes ([`Regions::slab`]) it enters.
///
/// Per axis, the beam is inside region `r`'s grown slab over one interval of
/// `t`, and these intervals come in order along the beam; a region is reached
/// where its three intervals overlap. A sweep over the interval starts emits
/// each region once, when its last interval opens.
fn regions_of_beam(o: [f64; 3], beam: &Beam, number: u32, regions: &Regions, out: &mut Vec<PairWord>) {
    if !(beam.len > 0.0) {
        return;
    }
    let mut events: Vec<(f64, f64, u8, i32)> = Vec::new();
    for a in 0..3 {
        let (x0, x1) = (o[a], o[a] + beam.u[a] * beam.len);
        let (first, last) = regions.range(x0.min(x1), x0.max(x1));
        for r in first..=last {
            if let Some((t_in, t_out)) = slab_interval(o[a], beam.u[a], beam.len, regions.slab(r)) {
                events.push((t_in, t_out, a as u8, r));
            }
        }
    }
    events.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.2.cmp(&y.2)).then(x.3.cmp(&y.3)));
    // Open intervals per axis: (end, region index).
    let mut open: [Vec<(f64, i32)>; 3] = Default::default();
    for &(t_in, t_out, axis, r) in &events {
        for list in open.iter_mut() {
            list.retain(|&(end, _)| end > t_in);
        }
        let a = axis as usize;
        let (o1, o2) = ((a + 1) % 3, (a + 2) % 3);
        for &(_, r1) in &open[o1] {
            for &(_, r2) in &open[o2] {
                let mut c = [0i32; 3];
                c[a] = r;
                c[o1] = r1;
                c[o2] = r2;
                out.push(pair_word(BlockCoord(c).key(), number));
            }
        }
        open[a].push((t_out, r));
    }
}

/// Where along the beam (`x(t) = x0 + u·t`, `t ∈ [0, len]`) one axis lies in `slab`.
fn slab_interval(x0: f64, u: f64, len: f64, (lo, hi): (f64, f64)) -> Option<(f64, f64)> {
    let (t_in, t_out) = if u == 0.0 {
        if x0 < lo || x0 > hi {
            return None;
        }
        (0.0, len)
    } else {
        let (p, q) = ((lo - x0) / u, (hi - x0) / u);
        (p.min(q).max(0.0), p.max(q).min(len))
    };
    (t_in < t_out).then_some((t_in, t_out))
}

/// The parameter range (in metres along the beam) of the beam inside region
/// `r`'s grown box: outside it the beam is farther than `ell` from every cell
/// centre of the region.
pub(super) fn clip_to_region(o: [f64; 3], beam: &Beam, r: BlockCoord, regions: &Regions) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0.0f64, beam.len);
    for a in 0..3 {
        let (lo, hi) = slab_interval(o[a], beam.u[a], beam.len, regions.slab(r.0[a]))?;
        t0 = t0.max(lo);
        t1 = t1.min(hi);
    }
    (t0 < t1).then_some((t0, t1))
}

/// The blocks of a region's field that hold any evidence, with their cells in grid order.
fn blocks_of_region(
    region: BlockCoord,
    values: &[f32],
    regions: &Regions,
    geometry: &Geometry,
) -> Vec<(BlockKey, Vec<f32>)> {
    let (n, g, edge) = (geometry.cells_per_axis() as usize, regions.blocks, regions.edge as usize);
    let mut out = Vec::new();
    for bz in 0..g {
        for by in 0..g {
            for bx in 0..g {
                let mut cells = Vec::with_capacity(n * n * n);
                for z in 0..n {
                    for y in 0..n {
                        let at = (bz as usize * n + z) * edge * edge + (by as usize * n + y) * edge + bx as usize * n;
                        cells.extend_from_slice(&values[at..at + n]);
                    }
                }
                if cells.iter().any(|&v| v > 0.0) {
                    let b = BlockCoord([region.0[0] * g + bx, region.0[1] * g + by, region.0[2] * g + bz]);
                    out.push((b.key(), cells));
                }
            }
        }
    }
    out
}

/// Largest block edge in cells (block_depth ≤ 8).
const MAX_N: usize = 128;
/// Slack, in cells, of the analytic row and column ranges; `b² < ell²` decides.
const SLACK: f32 = 0.01;

/// Adds the integral of `beam` to the cells of `region` it reaches.
///
/// Rows run along the beam's dominant axis, so a row is mostly inside the
/// beam's reach and is evaluated whole; the outer two axes are narrowed to
/// the rows within `ell` of the beam.
pub(super) fn add_beam(
    values: &mut [f32],
    region: BlockCoord,
    o: [f64; 3],
    beam: &Beam,
    regions: &Regions,
    line: &LineKernel,
) {
    let n = regions.edge as usize;
    let res = regions.res;
    let first: [i32; 3] = std::array::from_fn(|a| regions.first_cell(region.0[a]));
    let ell = regions.ell;
    let Some((t0, t1)) = clip_to_region(o, beam, region, regions) else { return };
    let (u, len) = (beam.u, beam.len);
    // Coordinates relative to the piece's start keep f32 exact to well below a
    // millimetre however far the map reaches.
    let start: [f64; 3] = std::array::from_fn(|a| o[a] + u[a] * t0);
    let piece_len = (t1 - t0) as f32;
    // The box clips nothing a cell of the block can reach (a cell's support lies
    // inside it), so only the beam's own ends cut a cell's chord short.
    let whole = t0 > 0.0 && t1 < len;
    // Axes: `inner` (rows) the beam's dominant one, `outer` its least.
    let mut axes = [0usize, 1, 2];
    axes.sort_by(|&a, &b| u[b].abs().total_cmp(&u[a].abs()));
    let [inner, middle, outer] = axes;
    let stride = |a: usize| [1, n, n * n][a];
    let mut rel = [[0f32; MAX_N]; 3];
    let mut span = [(0usize, 0usize); 3];
    for a in 0..3 {
        let (x0, x1) = (start[a], start[a] + u[a] * (t1 - t0));
        let (lo, hi) = (x0.min(x1) - ell, x0.max(x1) + ell);
        let c_lo = (((lo / res) - 0.5).ceil() as i64).max(first[a] as i64);
        let c_hi = (((hi / res) - 0.5).floor() as i64).min(first[a] as i64 + n as i64 - 1);
        if c_lo > c_hi {
            return;
        }
        span[a] = ((c_lo - first[a] as i64) as usize, (c_hi - first[a] as i64) as usize + 1);
        for c in c_lo..=c_hi {
            rel[a][(c - first[a] as i64) as usize] = ((c as f64 + 0.5) * res - start[a]) as f32;
        }
    }
    let uf = u.map(|v| v as f32);
    let (ellf, inv_res, ell_sq) = (ell as f32, 1.0 / res as f32, line.ell_sq);
    let mid_first = rel[middle][span[middle].0];
    // The part of the beam within ell of an outer layer, and so the middle rows it reaches.
    let rows_of_layer = |r_out: f32| -> Option<(usize, usize)> {
        let (mut t_lo, mut t_hi) = (-ellf, piece_len + ellf);
        if uf[outer].abs() > 1e-6 {
            let (p, q) = ((r_out - ellf) / uf[outer], (r_out + ellf) / uf[outer]);
            t_lo = t_lo.max(p.min(q));
            t_hi = t_hi.min(p.max(q));
        } else if r_out.abs() >= ellf {
            return None;
        }
        if t_lo > t_hi {
            return None;
        }
        let (m_a, m_b) = (uf[middle] * t_lo, uf[middle] * t_hi);
        let i_lo = (((m_a.min(m_b) - ellf - mid_first) * inv_res - SLACK).ceil() as i64).max(0) as usize;
        let i_hi = (((m_a.max(m_b) + ellf - mid_first) * inv_res + SLACK).floor() as i64 + 1).max(0) as usize;
        Some(((i_lo + span[middle].0).min(span[middle].1), (i_hi + span[middle].0).min(span[middle].1)))
    };
    let (inner_rel, (in_lo, in_hi)) = (&rel[inner], span[inner]);
    for c_out in span[outer].0..span[outer].1 {
        let r_out = rel[outer][c_out];
        let Some((m_lo, m_hi)) = rows_of_layer(r_out) else { continue };
        for c_mid in m_lo..m_hi {
            let r_mid = rel[middle][c_mid];
            let (d_rest, r2_rest) = (r_mid * uf[middle] + r_out * uf[outer], r_mid * r_mid + r_out * r_out);
            let row = c_out * stride(outer) + c_mid * stride(middle);
            for c_in in in_lo..in_hi {
                let r_in = inner_rel[c_in];
                let along = r_in * uf[inner] + d_rest;
                let b2 = (r_in * r_in + r2_rest - along * along).max(0.0);
                if b2 < ell_sq {
                    let v = if whole { line.chord(b2) } else { line.segment(b2, -along, piece_len - along) };
                    values[row + c_in * stride(inner)] += v;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Σ k(|c − s|)·h` over samples `s` every `h` along the segment, at every cell of `field`.
    fn brute_force(
        origin: [f32; 3],
        end: [f32; 3],
        geometry: &Geometry,
        kernel: &SparseKernel,
        h: f64,
    ) -> Vec<(BlockKey, usize, f64)> {
        let o = origin.map(f64::from);
        let d: [f64; 3] = std::array::from_fn(|a| end[a] as f64 - o[a]);
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let steps = (len / h).ceil() as usize;
        let h = len / steps as f64;
        let samples: Vec<[f64; 3]> =
            (0..steps).map(|i| std::array::from_fn(|a| o[a] + d[a] * (i as f64 + 0.5) * h / len)).collect();
        let res = geometry.resolution();
        let ell = kernel.ell;
        let lo: [i32; 3] = std::array::from_fn(|a| ((o[a].min(end[a] as f64) - ell) / res).floor() as i32 - 1);
        let hi: [i32; 3] = std::array::from_fn(|a| ((o[a].max(end[a] as f64) + ell) / res).ceil() as i32 + 1);
        let mut out = Vec::new();
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                for z in lo[2]..=hi[2] {
                    let c = geometry.cell_center(crate::CellIndex([x, y, z]));
                    let sum: f64 = samples
                        .iter()
                        .map(|s| {
                            kernel.value(((c[0] - s[0]).powi(2) + (c[1] - s[1]).powi(2) + (c[2] - s[2]).powi(2)).sqrt())
                        })
                        .sum::<f64>()
                        * h;
                    if sum > 0.0 {
                        let (b, local) = geometry.locate(crate::CellIndex([x, y, z]));
                        out.push((b.key(), local, sum));
                    }
                }
            }
        }
        out
    }

    fn value_at(field: &FreeField, key: BlockKey, local: usize) -> f64 {
        field.blocks.binary_search_by_key(&key, |b| b.0).map(|b| field.blocks[b].1[local] as f64).unwrap_or(0.0)
    }

    #[test]
    fn one_beam_equals_a_fine_sum() {
        let geometry = Geometry::new(0.1, 3).unwrap();
        for (kernel, origin, end) in [
            (SparseKernel { sf2: 1.0, ell: 0.2 }, [0.03f32, 0.01, 0.02], [3.37f32, 1.21, 0.53]),
            (SparseKernel { sf2: 1.0, ell: 0.3 }, [-0.41, 0.77, 1.0], [-2.9, -1.3, 0.12]),
            (SparseKernel { sf2: 1.0, ell: 0.2 }, [0.35, 0.35, 0.05], [0.35, 0.35, 2.45]),
        ] {
            let field = FreeField::new(origin, &[end], &geometry, &kernel);
            // The free segment stops ell short of the return.
            let len = (0..3).map(|a| (end[a] - origin[a]).powi(2)).sum::<f32>().sqrt();
            let free_end: [f32; 3] =
                std::array::from_fn(|a| origin[a] + (end[a] - origin[a]) * (1.0 - kernel.ell as f32 / len));
            let want = brute_force(origin, free_end, &geometry, &kernel, 1e-4);
            assert!(want.len() > 100);
            let mut worst: f64 = 0.0;
            for &(key, local, v) in &want {
                worst = worst.max((value_at(&field, key, local) - v).abs());
            }
            // No cell outside the brute force's has evidence.
            let total: f64 = field.blocks.iter().flat_map(|b| &b.1).map(|&v| v as f64).sum();
            let covered: f64 = want.iter().map(|&(k, l, _)| value_at(&field, k, l)).sum();
            assert!((total - covered).abs() < 1e-6, "{total} vs {covered}");
            assert!(worst < 1e-4, "worst {worst}");
        }
    }

    #[test]
    fn the_field_does_not_depend_on_the_thread_count() {
        let geometry = Geometry::new(0.1, 3).unwrap();
        let kernel = SparseKernel { sf2: 1.0, ell: 0.2 };
        let ends: Vec<[f32; 3]> = (0..3000)
            .map(|i| {
                let a = i as f32 * 0.0123;
                [8.0 * a.cos(), 8.0 * a.sin(), -1.0 + (i % 7) as f32 * 0.3]
            })
            .collect();
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| FreeField::new([0.1, 0.2, 0.3], &ends, &geometry, &kernel))
        };
        let one = run(1);
        assert!(one.blocks.len() > 100);
        let bits = |f: &FreeField| f.blocks.iter().flat_map(|b| &b.1).map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&one), bits(&run(2)));
        assert!(one.keys().eq(run(3).keys()));
    }
}
