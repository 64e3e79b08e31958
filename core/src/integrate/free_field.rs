//! Dense free space: every beam's free segment, integrated against the kernel,
//! for every cell within its reach (`free_space: dense`). A beam's free
//! segment runs from the sensor to `ell` short of its return, where the
//! kernel would reach the return's own cell.
//!
//! Space is cut into regions, cubes of 16 cells a side (whole blocks), and
//! each beam into (region, beam) pairs, one per region whose cells it
//! passes, found by walking the beam from region to region. Every region
//! within a kernel's reach of such a region gets a field: summed through the
//! lattice (`free_stencil`) where a region near it is crowded, else beam by
//! beam with the exact line integral of the beams passing around it. Each
//! region's sums run in beam order on one task, so the field is bit-identical
//! for any thread count.
//! The field is computed once per scan and added, scaled, to every layer that
//! asks for it (occupancy's free channel, the semantic free class).

use rayon::prelude::*;

use super::free_stencil::{add_by_stencil, core_mass, shifted, Stencil};
use super::line_kernel::LineKernel;
use crate::geometry::{floor_i64, BlockCoord, BlockKey, Geometry};
use crate::grid::LayerGrid;
use crate::kernel::SparseKernel;

/// Beams per parallel task when cutting beams into pairs.
const CHUNK: usize = 512;

/// One scan's free evidence: per block with any, `∫ k` over its cells, in metres of beam.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FreeField {
    /// The cells of each region with evidence, `edge³` of them, x fastest.
    regions: Vec<Vec<f32>>,
    /// Blocks with evidence in ascending key order: region and first cell in it.
    blocks: Vec<(BlockKey, u32, u32)>,
    /// Cells per block axis, and per region axis.
    n: usize,
    edge: usize,
    /// (region, beam) pairs: a beam through a region's cells.
    pub pairs: usize,
}

/// A (region, beam) pair: a beam through a region's cells.
type Pair = (BlockCoord, u32);

/// A region's cells and its blocks with evidence (key, first cell).
type RegionField = (Vec<f32>, Vec<(BlockKey, usize)>);

/// The (region, beam) pairs grouped into runs of one region each, regions
/// ascending and each run's beams in beam order.
struct Runs {
    /// Each run's region, ascending.
    keys: Vec<BlockKey>,
    /// Where each run starts in `beams`, and the end.
    starts: Vec<usize>,
    beams: Vec<u32>,
}

/// Most counting-sort bins per pair before a comparison sort is the cheaper.
const BINS_PER_PAIR: usize = 4;

impl Runs {
    /// Groups `pairs`, listed in beam order. A counting sort over the box of
    /// regions the scan reaches keeps that order within each region; a scan
    /// whose box is large for its pairs is sorted by comparison instead.
    fn new(pairs: &[Pair]) -> Runs {
        let mut lo = [i32::MAX; 3];
        let mut hi = [i32::MIN; 3];
        for (r, _) in pairs {
            for a in 0..3 {
                lo[a] = lo[a].min(r.0[a]);
                hi[a] = hi[a].max(r.0[a]);
            }
        }
        let dims: [usize; 3] = std::array::from_fn(|a| (hi[a] as i64 - lo[a] as i64 + 1).max(0) as usize);
        match dims.iter().try_fold(1usize, |b, &d| b.checked_mul(d)) {
            Some(bins) if bins <= BINS_PER_PAIR * pairs.len() + 4096 => Runs::counted(pairs, lo, dims),
            _ => Runs::compared(pairs),
        }
    }

    /// The counting sort, over the regions `lo + [0, dims)`, which hold every pair's.
    fn counted(pairs: &[Pair], lo: [i32; 3], dims: [usize; 3]) -> Runs {
        // Bins in (x, y, z) order, z fastest: the order of block keys.
        let bin = |r: BlockCoord| {
            let d: [usize; 3] = std::array::from_fn(|a| (r.0[a] - lo[a]) as usize);
            (d[0] * dims[1] + d[1]) * dims[2] + d[2]
        };
        let mut next = vec![0usize; dims.iter().product()];
        for &(r, _) in pairs {
            next[bin(r)] += 1;
        }
        // Counts become each bin's first slot.
        let (mut keys, mut starts, mut at) = (Vec::new(), Vec::new(), 0);
        for (b, count) in next.iter_mut().enumerate() {
            if *count > 0 {
                let d = [b / (dims[1] * dims[2]), b / dims[2] % dims[1], b % dims[2]];
                keys.push(BlockCoord(std::array::from_fn(|a| lo[a] + d[a] as i32)).key());
                starts.push(at);
            }
            (*count, at) = (at, at + *count);
        }
        starts.push(at);
        let mut beams = vec![0u32; pairs.len()];
        for &(r, beam) in pairs {
            let slot = &mut next[bin(r)];
            beams[*slot] = beam;
            *slot += 1;
        }
        Runs { keys, starts, beams }
    }

    fn compared(pairs: &[Pair]) -> Runs {
        let mut sorted: Vec<(BlockKey, u32)> = pairs.iter().map(|&(r, b)| (r.key(), b)).collect();
        sorted.par_sort_unstable();
        let starts: Vec<usize> =
            (0..sorted.len()).filter(|&i| i == 0 || sorted[i].0 != sorted[i - 1].0).chain([sorted.len()]).collect();
        let keys = starts[..starts.len() - 1].iter().map(|&i| sorted[i].0).collect();
        Runs { keys, starts, beams: sorted.into_iter().map(|p| p.1).collect() }
    }

    fn len(&self) -> usize {
        self.keys.len()
    }

    fn find(&self, region: BlockCoord) -> Option<usize> {
        self.keys.binary_search(&region.key()).ok()
    }

    /// The beam numbers of run `j`, ascending.
    fn beams(&self, j: usize) -> impl ExactSizeIterator<Item = u32> + '_ {
        self.beams[self.starts[j]..self.starts[j + 1]].iter().copied()
    }
}

/// A beam from the scan's origin: direction, its reciprocal (infinite on
/// an axis the beam does not move along) and length.
#[derive(Clone, Copy)]
pub(super) struct Beam {
    pub(super) u: [f64; 3],
    pub(super) inv: [f64; 3],
    pub(super) len: f64,
}

impl Beam {
    pub(super) fn new(u: [f64; 3], len: f64) -> Beam {
        Beam { u, inv: u.map(|v| 1.0 / v), len }
    }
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

/// Region edge the pieces aim for, in cells; every region edge (this, or a
/// larger power-of-two block) is a multiple of it, as the convolution needs.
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

    /// Region `r`'s cells on one axis.
    fn cells(&self, r: i32) -> (f64, f64) {
        let first = self.first_cell(r) as f64;
        (first * self.res, (first + self.edge as f64) * self.res)
    }

    /// Region `r`'s cell centres on one axis, grown by `ell`.
    fn slab(&self, r: i32) -> (f64, f64) {
        let first = self.first_cell(r) as f64;
        ((first + 0.5) * self.res - self.ell, (first + self.edge as f64 - 0.5) * self.res + self.ell)
    }

    /// The region whose cells hold coordinate `x` on one axis.
    fn of(&self, x: f64) -> i32 {
        floor_i64(((x / self.res) - self.offset as f64) / self.edge as f64) as i32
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
                Beam::new(d.map(|v| if free > 0.0 { v / len } else { 0.0 }), free.max(0.0))
            })
            .collect();
        let pairs: Vec<Pair> = beams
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
        let runs = Runs::new(&pairs);
        let line = LineKernel::new(kernel);
        let stencil = Stencil::new(kernel, &regions);
        let edge = regions.edge as usize;
        let near = stencil.neighbourhood();
        let beams_of = |j: usize| runs.beams(j).map(|b| &beams[b as usize]);
        // Every region within a kernel's reach of a beam's cells, and whether
        // it sums through the lattice: where a region near it is crowded.
        let crowded: Vec<bool> = (0..runs.len()).map(|j| stencil.pays_off(runs.beams(j).len())).collect();
        let mut targets: Vec<BlockKey> =
            runs.keys.iter().flat_map(|k| near.iter().map(move |&d| shifted(k.coord(), d).key())).collect();
        targets.par_sort_unstable();
        targets.dedup();
        let near_crowded = |c: BlockCoord| near.iter().any(|&d| runs.find(shifted(c, d)).is_some_and(|j| crowded[j]));
        let by_lattice: Vec<bool> = targets.par_iter().map(|k| near_crowded(k.coord())).collect();
        let lattice_near = |c: BlockCoord| {
            near.iter().any(|&d| targets.binary_search(&shifted(c, d).key()).is_ok_and(|i| by_lattice[i]))
        };
        let masses: Vec<Option<Vec<f32>>> = (0..runs.len())
            .into_par_iter()
            .map(|j| {
                let region = runs.keys[j].coord();
                lattice_near(region).then(|| core_mass(region, o, beams_of(j), &regions, &stencil))
            })
            .collect();
        let mass_of = |c: BlockCoord| runs.find(c).and_then(|j| masses[j].as_deref());
        let n = geometry.cells_per_axis() as usize;
        // Each region with evidence: its cells and its blocks with any (key, first cell).
        let fields: Vec<RegionField> = (0..targets.len())
            .into_par_iter()
            .filter_map(|i| {
                let region = targets[i].coord();
                let mut values = vec![0f32; edge * edge * edge];
                if by_lattice[i] {
                    add_by_stencil(&mut values, region, mass_of, &regions, &stencil);
                } else {
                    // The beams through the cells around it, in beam order.
                    let mut numbers: Vec<u32> = near
                        .iter()
                        .filter_map(|&d| runs.find(shifted(region, d)))
                        .flat_map(|j| runs.beams(j))
                        .collect();
                    numbers.sort_unstable();
                    numbers.dedup();
                    for b in numbers {
                        add_beam(&mut values, region, o, &beams[b as usize], &regions, &line);
                    }
                }
                let blocks = blocks_of_region(region, &values, &regions, n);
                (!blocks.is_empty()).then_some((values, blocks))
            })
            .collect();
        let mut blocks: Vec<(BlockKey, u32, u32)> = fields
            .iter()
            .enumerate()
            .flat_map(|(i, (_, blocks))| blocks.iter().map(move |&(key, first)| (key, i as u32, first as u32)))
            .collect();
        blocks.par_sort_unstable_by_key(|b| b.0);
        let regions = fields.into_iter().map(|f| f.0).collect();
        FreeField { regions, blocks, n, edge, pairs: pairs.len() }
    }

    /// Block `i`'s cells in the grid's cell order (z, y, x fastest), row by row.
    fn rows(&self, i: usize) -> impl Iterator<Item = &[f32]> + '_ {
        let (_, region, first) = self.blocks[i];
        let (cells, n) = (&self.regions[region as usize], self.n);
        row_starts(first as usize, n, self.edge).map(move |at| &cells[at..at + n])
    }

    /// The field at cell `local` of block `key` (0 where it has none).
    pub fn value(&self, key: BlockKey, local: usize) -> f32 {
        let Ok(i) = self.blocks.binary_search_by_key(&key, |b| b.0) else { return 0.0 };
        self.rows(i).nth(local / self.n).map_or(0.0, |row| row[local % self.n])
    }

    /// Every block's cells, in key order.
    pub fn cells(&self) -> impl Iterator<Item = f32> + '_ {
        (0..self.blocks.len()).flat_map(|i| self.rows(i).flatten().copied())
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
        planes.into_par_iter().enumerate().for_each(|(i, plane)| {
            for (out, row) in plane.chunks_exact_mut(self.n).zip(self.rows(i)) {
                add_scaled(out, row, value);
            }
        });
    }
}

/// `out += value × row`, eight cells at a time: a loop of fixed width
/// vectorises where one of a block row's runtime width does not.
fn add_scaled(out: &mut [f32], row: &[f32], value: f32) {
    let mut outs = out.chunks_exact_mut(8);
    let mut rows = row.chunks_exact(8);
    for (o, r) in outs.by_ref().zip(rows.by_ref()) {
        let (o, r): (&mut [f32; 8], &[f32; 8]) = (o.try_into().expect("eight"), r.try_into().expect("eight"));
        for (s, &f) in o.iter_mut().zip(r) {
            *s += value * f;
        }
    }
    for (s, &f) in outs.into_remainder().iter_mut().zip(rows.remainder()) {
        *s += value * f;
    }
}

/// Pairs of beam number `beam` with every region whose cells it passes, in
/// order along the beam: a walk from region to region, crossing next the
/// region face the beam meets first. A region the beam meets only at an edge
/// or corner may be listed; it gets nothing (`clip_to_cells` is empty).
fn regions_of_beam(o: [f64; 3], beam: &Beam, number: u32, regions: &Regions, out: &mut Vec<Pair>) {
    if !(beam.len > 0.0) {
        return;
    }
    let side = regions.edge as f64 * regions.res;
    let mut r: [i32; 3] = std::array::from_fn(|a| regions.of(o[a]));
    let mut next = [f64::INFINITY; 3];
    let mut delta = [f64::INFINITY; 3];
    let mut step = [0i32; 3];
    for a in 0..3 {
        if beam.inv[a].is_finite() {
            let (lo, hi) = regions.cells(r[a]);
            let face = if beam.u[a] > 0.0 { hi } else { lo };
            next[a] = (face - o[a]) * beam.inv[a];
            delta[a] = side * beam.inv[a].abs();
            step[a] = if beam.u[a] > 0.0 { 1 } else { -1 };
        }
    }
    loop {
        out.push((BlockCoord(r), number));
        let a = if next[0] <= next[1] && next[0] <= next[2] {
            0
        } else if next[1] <= next[2] {
            1
        } else {
            2
        };
        if next[a] >= beam.len {
            return;
        }
        r[a] += step[a];
        next[a] += delta[a];
    }
}

/// Where along the beam (`x(t) = x0 + u·t`, `t ∈ [0, len]`) one axis lies in
/// `slab` (half-open: a beam on a boundary belongs to one side).
fn slab_interval(x0: f64, u: f64, inv: f64, len: f64, (lo, hi): (f64, f64)) -> Option<(f64, f64)> {
    let (t_in, t_out) = if u == 0.0 {
        if x0 < lo || x0 >= hi {
            return None;
        }
        (0.0, len)
    } else {
        let (p, q) = ((lo - x0) * inv, (hi - x0) * inv);
        (p.min(q).max(0.0), p.max(q).min(len))
    };
    (t_in < t_out).then_some((t_in, t_out))
}

/// The parameter range (in metres along the beam) of the beam inside region
/// `r`'s grown box: outside it the beam is farther than `ell` from every cell
/// centre of the region.
pub(super) fn clip_to_region(o: [f64; 3], beam: &Beam, r: BlockCoord, regions: &Regions) -> Option<(f64, f64)> {
    clip(o, beam, |a| regions.slab(r.0[a]))
}

/// The parameter range of the beam inside region `r`'s own cells.
pub(super) fn clip_to_cells(o: [f64; 3], beam: &Beam, r: BlockCoord, regions: &Regions) -> Option<(f64, f64)> {
    clip(o, beam, |a| regions.cells(r.0[a]))
}

/// The parameter range of the beam inside the box of the per-axis `slab`s.
fn clip(o: [f64; 3], beam: &Beam, slab: impl Fn(usize) -> (f64, f64)) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0.0f64, beam.len);
    for a in 0..3 {
        let (lo, hi) = slab_interval(o[a], beam.u[a], beam.inv[a], beam.len, slab(a))?;
        t0 = t0.max(lo);
        t1 = t1.min(hi);
    }
    (t0 < t1).then_some((t0, t1))
}

/// The blocks of a region's field that hold any evidence: key and first cell.
fn blocks_of_region(region: BlockCoord, values: &[f32], regions: &Regions, n: usize) -> Vec<(BlockKey, usize)> {
    let (g, edge) = (regions.blocks as usize, regions.edge as usize);
    // Per row of blocks (bz, by), lane by lane over its rows: whether a cell is
    // positive, in one pass in memory order and in fixed-width loops that vectorise.
    let mut any = vec![false; g * g * g];
    let mut lanes = vec![0u32; g * edge];
    let mut rows = values.chunks_exact(edge);
    for bz in 0..g {
        lanes.fill(0);
        for _ in 0..n {
            for lane in lanes.chunks_exact_mut(edge) {
                for row in rows.by_ref().take(n) {
                    or_positive(lane, row);
                }
            }
        }
        for (by, lane) in lanes.chunks_exact(edge).enumerate() {
            for (bx, cells) in lane.chunks_exact(n).enumerate() {
                any[(bz * g + by) * g + bx] = cells.iter().any(|&l| l != 0);
            }
        }
    }
    let blocks = (0..g).flat_map(move |bz| (0..g).flat_map(move |by| (0..g).map(move |bx| [bx, by, bz])));
    blocks
        .zip(any)
        .filter(|&(_, any)| any)
        .map(|(b, _)| {
            let first = (b[2] * edge * edge + b[1] * edge + b[0]) * n;
            (BlockCoord(std::array::from_fn(|a| region.0[a] * g as i32 + b[a] as i32)).key(), first)
        })
        .collect()
}

/// `lane[i] |= row[i] > 0` for finite floats, which are positive exactly
/// where their bits are as an i32; sixteen at a time.
fn or_positive(lane: &mut [u32], row: &[f32]) {
    let positive = |l: &mut u32, v: &f32| *l |= u32::from(v.to_bits() as i32 > 0);
    let mut lanes = lane.chunks_exact_mut(16);
    let mut rows = row.chunks_exact(16);
    for (l, r) in lanes.by_ref().zip(rows.by_ref()) {
        let (l, r): (&mut [u32; 16], &[f32; 16]) = (l.try_into().expect("16"), r.try_into().expect("16"));
        l.iter_mut().zip(r).for_each(|(l, v)| positive(l, v));
    }
    lanes.into_remainder().iter_mut().zip(rows.remainder()).for_each(|(l, v)| positive(l, v));
}

/// Where the rows (z, y; x fastest) of a block of `n` cells a side whose
/// first cell is at `first` start in a region's cells, `edge` a side.
fn row_starts(first: usize, n: usize, edge: usize) -> impl Iterator<Item = usize> {
    (0..n).flat_map(move |z| (0..n).map(move |y| first + z * edge * edge + y * edge))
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
        field.value(key, local) as f64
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
            let total: f64 = field.cells().map(|v| v as f64).sum();
            let covered: f64 = want.iter().map(|&(k, l, _)| value_at(&field, k, l)).sum();
            assert!((total - covered).abs() < 1e-6, "{total} vs {covered}");
            assert!(worst < 1e-4, "worst {worst}");
        }
    }

    #[test]
    fn the_walk_lists_every_region_a_beam_passes_once() {
        let geometry = Geometry::new(0.1, 3).unwrap();
        let regions = Regions::new(&geometry, 0.3);
        let o = [0.37, -0.41, 1.2];
        let mut listed = 0;
        for i in 0..400 {
            let (az, el) = (i as f64 * 0.0157, -0.6 + (i % 13) as f64 * 0.1);
            let u = [az.cos() * el.cos(), az.sin() * el.cos(), el.sin()];
            // Axis-aligned beams too, one of them along a region face.
            let u = if i < 3 { std::array::from_fn(|a| if a == i { 1.0 } else { 0.0 }) } else { u };
            let beam = Beam::new(u, 3.0 + (i % 7) as f64 * 2.5);
            let mut out = Vec::new();
            regions_of_beam(o, &beam, i as u32, &regions, &mut out);
            let walked: std::collections::BTreeSet<BlockKey> = out.iter().map(|p| p.0.key()).collect();
            assert_eq!(walked.len(), out.len(), "a region listed twice");
            for x in -12..=12 {
                for y in -12..=12 {
                    for z in -12..=12 {
                        let r = BlockCoord([x, y, z]);
                        if clip_to_cells(o, &beam, r, &regions).is_some() {
                            assert!(walked.contains(&r.key()), "beam {i} passes {r:?} unlisted");
                        }
                    }
                }
            }
            listed += out.len();
        }
        assert!(listed > 2000);
    }

    #[test]
    fn both_sorts_group_pairs_alike() {
        let geometry = Geometry::new(0.1, 3).unwrap();
        let regions = Regions::new(&geometry, 0.3);
        let mut pairs = Vec::new();
        for i in 0..300u32 {
            let a = i as f64 * 0.021;
            let beam = Beam::new([a.cos() * 0.9, a.sin() * 0.9, 0.3f64.sin()], 4.0 + (i % 11) as f64 * 3.0);
            regions_of_beam([0.2, -0.7, 0.4], &beam, i, &regions, &mut pairs);
        }
        let fields = |r: &Runs| (r.keys.clone(), r.starts.clone(), r.beams.clone());
        let counted = Runs::new(&pairs);
        assert!(counted.len() > 50);
        assert_eq!(fields(&counted), fields(&Runs::compared(&pairs)));
        // A pair far off makes the box too large to count over.
        pairs.push((BlockCoord([5000, 0, -5000]), 300));
        let far = Runs::new(&pairs);
        assert_eq!(far.len(), counted.len() + 1);
        assert_eq!(fields(&far), fields(&Runs::compared(&pairs)));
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
        assert!(one.keys().count() > 100);
        let bits = |f: &FreeField| f.cells().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&one), bits(&run(2)));
        assert!(one.keys().eq(run(3).keys()));
    }
}
