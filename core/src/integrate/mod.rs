//! Sparse kernel integration: the per-scan sums `Σ_i k(|x − x_i|)·payload_i`
//! for every cell `x` that a training point reaches, folded into a layer grid.
//!
//! Work is grouped by target block; each block is updated by one task, with
//! its points in increasing index order, so the result is bit-identical for
//! any number of threads.

use rayon::prelude::*;
use smallvec::SmallVec;

use crate::compat::Compat;
use crate::geometry::{floor_i64, BlockCoord, BlockKey, Geometry};
use crate::grid::LayerGrid;
use crate::kernel::KernelTable;
use crate::radix::{bits, run_starts, scatter_by_bucket, sort_words};

/// Which (point, cell) pairs contribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Support {
    /// Every point within `ell` of a cell centre, once. Only blocks that get
    /// evidence are allocated.
    Exact,
    /// LA3DM: a point reaches only the cells of its own block(s) (closed
    /// boxes: a point on a face is in both blocks) and their 6 face
    /// neighbours; every such block is allocated, evidence or not.
    La3dm,
}

impl From<Compat> for Support {
    /// The support each inference mode uses.
    fn from(compat: Compat) -> Self {
        match compat {
            Compat::Exact => Support::Exact,
            Compat::La3dm => Support::La3dm,
        }
    }
}

/// What one integration did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct IntegrateReport {
    pub pairs: usize,
    pub blocks_touched: usize,
    pub blocks_created: usize,
}

/// Squared distance with the one association every caller uses, so the sparse
/// loops and brute-force checks agree to the bit.
#[inline(always)]
pub fn dist_sq(dx: f32, dy: f32, dz: f32) -> f32 {
    (dz * dz + dy * dy) + dx * dx
}

const FACE_OFFSETS: [[i32; 3]; 7] = [[0, 0, 0], [-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], [0, 0, -1], [0, 0, 1]];

/// Points per parallel task when generating pairs.
const CHUNK: usize = 2048;
/// Slack (in cells) on analytically computed cell ranges; the `k > 0` test decides.
const RANGE_SLACK: f64 = 1e-4;
/// Largest block edge in cells (block_depth ≤ 8).
const MAX_N: usize = 128;
/// Blocks of this edge (block_depth 3, the default) are folded a whole row at
/// a time: a fixed trip count the compiler unrolls and vectorises; cells beyond
/// the support get `k = 0`.
const WHOLE_ROW: usize = 4;
/// Most blocks a point's support may span per axis; [`check_support`] enforces it.
pub const MAX_BLOCKS_PER_AXIS: usize = 32;

/// Whether a kernel of length scale `ell` fits the per-axis block budget of the sparse loops.
pub fn check_support(geometry: &Geometry, ell: f64) -> bool {
    2.0 * ell / geometry.block_size() + 3.0 <= MAX_BLOCKS_PER_AXIS as f64
}

struct Reach<'a> {
    geometry: &'a Geometry,
    table: &'a KernelTable,
    /// Support radius in cells.
    radius_cells: f64,
    inv_res: f64,
}

impl<'a> Reach<'a> {
    fn new(geometry: &'a Geometry, table: &'a KernelTable) -> Self {
        let inv_res = 1.0 / geometry.resolution();
        Reach { geometry, table, radius_cells: (table.support_sq() as f64).sqrt() * inv_res, inv_res }
    }

    /// Lattice range of cells whose centre may lie within the support, on one axis.
    #[inline]
    fn cell_range(&self, v: f32, radius_cells: f64) -> (i32, i32) {
        let u = v as f64 * self.inv_res - 0.5;
        let lo = floor_i64(u - radius_cells - RANGE_SLACK) + 1;
        let hi = floor_i64(u + radius_cells + RANGE_SLACK);
        (lo as i32, hi as i32)
    }

    /// Squared offset from `v` to the centre of cell `c`.
    #[inline]
    fn axis_sq(&self, v: f32, c: i32) -> f32 {
        let d = self.geometry.center_f32(c) - v;
        d * d
    }

    /// Blocks with at least one cell centre where the point's kernel is positive.
    fn exact_targets(&self, p: [f32; 3], emit: &mut impl FnMut(BlockKey)) {
        let g = self.geometry;
        let n = g.cells_per_axis();
        let mut first = [0i32; 3];
        let mut count = [0usize; 3];
        let mut near = [[0f32; MAX_BLOCKS_PER_AXIS]; 3];
        for a in 0..3 {
            let (cl, ch) = self.cell_range(p[a], self.radius_cells);
            let (bl, bh) = (g.block_of_cell_axis(cl), g.block_of_cell_axis(ch));
            first[a] = bl;
            count[a] = (bh - bl + 1).clamp(0, MAX_BLOCKS_PER_AXIS as i32) as usize;
            // The nearest centre of a block is that of the point's cell `m`, clamped
            // to the block; m ± 1 as well, against rounding at cell faces.
            let m = floor_i64(p[a] as f64 * self.inv_res) as i32;
            let around = [m - 1, m, m + 1].map(|c| (c, self.axis_sq(p[a], c)));
            for j in 0..count[a] {
                let lo = (bl + j as i32) * n - n / 2;
                let hi = lo + n - 1;
                near[a][j] = if m + 1 < lo {
                    self.axis_sq(p[a], lo)
                } else if m - 1 > hi {
                    self.axis_sq(p[a], hi)
                } else {
                    // Clamping m - 1 .. m + 1 to [lo, hi] only yields cells among them.
                    around.iter().filter(|(c, _)| (lo..=hi).contains(c)).fold(f32::INFINITY, |b, &(_, d)| b.min(d))
                };
            }
        }
        for z in 0..count[2] {
            for y in 0..count[1] {
                let zy = near[2][z] + near[1][y];
                for x in 0..count[0] {
                    if self.table.positive_sq(zy + near[0][x]) {
                        let b = BlockCoord([first[0] + x as i32, first[1] + y as i32, first[2] + z as i32]);
                        emit(b.key());
                    }
                }
            }
        }
    }

    fn la3dm_targets(&self, p: [f32; 3], emit: &mut impl FnMut(BlockKey)) {
        let base = self.geometry.la3dm_block_of(p);
        let s = self.geometry.block_size() as f32;
        // Closed boxes: a point exactly on a face also belongs to the neighbour.
        let mut choices = [[0i32; 3]; 3];
        let mut count = [1usize; 3];
        for a in 0..3 {
            let c = base.0[a] as f32 * s;
            if p[a] == c - s / 2.0 {
                choices[a][count[a]] = -1;
                count[a] += 1;
            }
            if p[a] == c + s / 2.0 {
                choices[a][count[a]] = 1;
                count[a] += 1;
            }
        }
        for &dz in &choices[2][..count[2]] {
            for &dy in &choices[1][..count[1]] {
                for &dx in &choices[0][..count[0]] {
                    let member = base.offset([dx, dy, dz]);
                    for o in FACE_OFFSETS {
                        emit(member.offset(o).key());
                    }
                }
            }
        }
    }
}

/// A training point's evidence: `(channel, value)` terms; every cell the
/// point reaches gets `stats[channel] += k·value` for each term.
pub type Evidence<const T: usize> = [(usize, f32); T];

/// One layer's training points and their evidence, to be folded into its grid.
pub struct FoldRequest {
    support: Support,
    positions: Vec<[f32; 3]>,
    /// Terms per point.
    stride: usize,
    /// Point `i`'s terms are `terms[i·stride..(i + 1)·stride]`.
    terms: Vec<(u32, f32)>,
}

impl FoldRequest {
    /// Evaluates `evidence` once per point. `k` is 0 for candidate cells outside
    /// the support, so values must be finite: adding `0·value` is then exact.
    pub fn new<const T: usize, E>(support: Support, positions: Vec<[f32; 3]>, evidence: E) -> Self
    where
        E: Fn(usize) -> Evidence<T> + Sync,
    {
        let terms: Vec<[(u32, f32); T]> =
            (0..positions.len()).into_par_iter().map(|i| evidence(i).map(|(c, v)| (c as u32, v))).collect();
        FoldRequest { support, positions, stride: T, terms: terms.into_flattened() }
    }

    pub fn support(&self) -> Support {
        self.support
    }

    pub fn positions(&self) -> &[[f32; 3]] {
        &self.positions
    }

    #[inline(always)]
    fn terms_of(&self, point: usize) -> &[(u32, f32)] {
        &self.terms[point * self.stride..(point + 1) * self.stride]
    }

    /// Whether `other` folds exactly the same points with the same support.
    pub fn same_points(&self, other: &FoldRequest) -> bool {
        self.support == other.support && same_positions(&self.positions, &other.positions)
    }
}

/// The same point, bit for bit.
fn same_point(a: &[f32; 3], b: &[f32; 3]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn same_positions(a: &[[f32; 3]], b: &[[f32; 3]]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(p, q)| same_point(p, q))
}

/// The folds a layer asks for while it takes in one scan. The map runs them
/// once every layer of the same dependency level has given its own: layers
/// that fold the same points share one pass over them (one kernel evaluation
/// per cell for all of them).
#[derive(Default)]
pub struct Folds {
    requests: Vec<FoldRequest>,
}

impl Folds {
    /// Asks for `evidence(i)` of every point `positions[i]` to be added to the
    /// layer's cells in reach. Cells see their points in index order, and a
    /// layer's folds run in the order it asks for them.
    pub fn add<const T: usize, E>(&mut self, support: Support, positions: Vec<[f32; 3]>, evidence: E)
    where
        E: Fn(usize) -> Evidence<T> + Sync,
    {
        if !positions.is_empty() {
            self.requests.push(FoldRequest::new(support, positions, evidence));
        }
    }

    pub fn into_requests(self) -> Vec<FoldRequest> {
        self.requests
    }
}

/// Accumulates kernel-weighted evidence of `positions` into `grid` (see [`FoldRequest::new`]).
pub fn integrate<const T: usize, E>(
    grid: &mut LayerGrid,
    geometry: &Geometry,
    table: &KernelTable,
    support: Support,
    positions: &[[f32; 3]],
    evidence: E,
) -> IntegrateReport
where
    E: Fn(usize) -> Evidence<T> + Sync,
{
    if positions.is_empty() {
        return IntegrateReport::default();
    }
    let request = FoldRequest::new(support, positions.to_vec(), evidence);
    let before = grid.len();
    let plan = Plan::new(grid, geometry, table, support, positions);
    let report = plan.fold(&mut [FoldTarget { grid: &mut *grid, request: &request }], geometry, table)[0];
    IntegrateReport { blocks_created: grid.len() - before, ..report }
}

/// The part of an integration that depends only on the training points: the
/// blocks they reach and, per block, its points in index order. Layers that
/// fold the same points in one scan share it (see [`PlanCache`]).
pub struct Plan {
    support: Support,
    positions: Vec<[f32; 3]>,
    /// Target blocks; block `b`'s points are `order[start[b]..start[b + 1]]`.
    keys: Vec<BlockKey>,
    start: Vec<u32>,
    order: Vec<u32>,
    /// Per point, the lattice range of cells its support may reach, per axis.
    reach_ranges: Vec<[(i32, i32); 3]>,
}

impl Plan {
    /// Plans an integration of `positions`, allocating the blocks they reach in
    /// `grid` (whose slots make the grouping a counting sort).
    pub fn new(
        grid: &mut LayerGrid,
        geometry: &Geometry,
        table: &KernelTable,
        support: Support,
        positions: &[[f32; 3]],
    ) -> Plan {
        let reach = Reach::new(geometry, table);
        // A (slot, point) pair is one word: the slot above the point's index.
        let index_bits = bits(positions.len().saturating_sub(1) as u64);
        let index_mask = (1u64 << index_bits) - 1;
        let word = |slot: u32, i: u32| (slot as u64) << index_bits | i as u64;
        // 1. (slot of the target block, point) pairs, in point order, per chunk of
        //    points. Blocks not yet allocated get MISSING and are noted with their key.
        let mut chunks: Vec<ChunkPairs> = positions
            .par_chunks(CHUNK)
            .enumerate()
            .map(|(c, chunk)| {
                let mut out = ChunkPairs { pairs: Vec::with_capacity(chunk.len() * 8), missing: Vec::new() };
                let mut cache = SlotCache::default();
                for (j, &p) in chunk.iter().enumerate() {
                    let i = (c * CHUNK + j) as u32;
                    let mut emit = |key| {
                        let slot = cache.slot(grid, key);
                        if slot == MISSING {
                            out.missing.push((out.pairs.len(), key));
                        }
                        out.pairs.push(word(slot, i));
                    };
                    match support {
                        Support::Exact => reach.exact_targets(p, &mut emit),
                        Support::La3dm => reach.la3dm_targets(p, &mut emit),
                    }
                }
                out
            })
            .collect();

        // 2. Missing blocks are allocated in key order, so slots are deterministic.
        let mut missing: Vec<BlockKey> = chunks.iter().flat_map(|c| c.missing.iter().map(|m| m.1)).collect();
        if !missing.is_empty() {
            missing.par_sort_unstable();
            missing.dedup();
            for k in &missing {
                grid.slot_or_insert(*k);
            }
            let g = &*grid;
            chunks.par_iter_mut().for_each(|c| {
                for &(at, key) in &c.missing {
                    let i = (c.pairs[at] & index_mask) as u32;
                    c.pairs[at] = word(g.slot(key).expect("allocated above"), i);
                }
            });
        }
        let pair_count: usize = chunks.iter().map(|c| c.pairs.len()).sum();

        // 3. Grouped by slot, stably, so each block sees its points in index order.
        //    The points' lattice reach is computed beside it.
        let blocks = grid.len();
        let group = || group_by_slot(&chunks, pair_count, index_bits, blocks);
        let reach_of = || {
            positions.par_iter().map(|p| std::array::from_fn(|a| reach.cell_range(p[a], reach.radius_cells))).collect()
        };
        let ((slots, start, order), reach_ranges) = rayon::join(group, reach_of);
        drop(chunks);
        Plan {
            support,
            positions: positions.to_vec(),
            keys: slots.iter().map(|&s| grid.key_of_slot(s)).collect(),
            start,
            order,
            reach_ranges,
        }
    }

    /// This plan narrowed to `positions`, if they are its points with some left
    /// out (in order): a point's target blocks do not depend on the others, so
    /// this is the plan [`Plan::new`] would make for them, without the search.
    /// Blocks keep this plan's order; a fold allocates those its grid lacks.
    pub fn restricted(&self, support: Support, positions: &[[f32; 3]]) -> Option<Plan> {
        if support != self.support || positions.len() >= self.positions.len() {
            return None;
        }
        // The earliest match of each point: any match has the same position, so the same targets.
        let mut new_of = vec![NOT_KEPT; self.positions.len()];
        let mut old_of = Vec::with_capacity(positions.len());
        let mut at = 0;
        for (j, p) in positions.iter().enumerate() {
            at += self.positions[at..].iter().position(|q| same_point(p, q))?;
            new_of[at] = j as u32;
            old_of.push(at);
            at += 1;
        }
        let kept: Vec<NarrowedBlocks> = (0..self.keys.len().div_ceil(RESTRICT_CHUNK))
            .into_par_iter()
            .map(|c| {
                let blocks = c * RESTRICT_CHUNK..((c + 1) * RESTRICT_CHUNK).min(self.keys.len());
                let span = self.start[blocks.start] as usize..self.start[blocks.end] as usize;
                let (mut sizes, mut order) = (Vec::with_capacity(blocks.len()), vec![0u32; span.len()]);
                let mut kept = 0;
                for b in blocks {
                    let before = kept;
                    for &i in &self.order[self.start[b] as usize..self.start[b + 1] as usize] {
                        // Branch-free: a point left out is overwritten by the next one kept.
                        let j = new_of[i as usize];
                        order[kept] = j;
                        kept += (j != NOT_KEPT) as usize;
                    }
                    if kept > before {
                        sizes.push((self.keys[b], (kept - before) as u32));
                    }
                }
                order.truncate(kept);
                (sizes, order)
            })
            .collect();
        let mut plan = Plan {
            support,
            positions: positions.to_vec(),
            keys: Vec::new(),
            start: vec![0],
            order: Vec::with_capacity(kept.iter().map(|k| k.1.len()).sum()),
            reach_ranges: old_of.iter().map(|&i| self.reach_ranges[i]).collect(),
        };
        for (sizes, order) in kept {
            for (key, size) in sizes {
                plan.keys.push(key);
                plan.start.push(plan.start.last().expect("starts at 0") + size);
            }
            plan.order.extend(order);
        }
        Some(plan)
    }

    /// (block, point) pairs of the plan.
    pub fn pairs(&self) -> usize {
        self.order.len()
    }

    /// Whether this plan is for exactly these points.
    pub fn is_for(&self, support: Support, positions: &[[f32; 3]]) -> bool {
        self.support == support && same_positions(&self.positions, positions)
    }

    /// Folds each target's request (all for the planned points) into its grid,
    /// allocating the planned blocks a grid lacks (in key order) and the planes
    /// the points name. Each block is folded by one task, for all targets at
    /// once: the kernel is evaluated once per cell.
    pub fn fold(&self, targets: &mut [FoldTarget], geometry: &Geometry, table: &KernelTable) -> Vec<IntegrateReport> {
        let blocks = self.keys.len();
        let points_of = |b: usize| &self.order[self.start[b] as usize..self.start[b + 1] as usize];
        let requests: Vec<&FoldRequest> = targets.iter().map(|t| t.request).collect();
        // The points themselves are compared where the plan is looked up (`PlanCache::plan_for`).
        assert!(
            requests.iter().all(|r| r.support == self.support && r.positions.len() == self.positions.len()),
            "a fold request for other points than the plan's"
        );
        debug_assert!(requests.iter().all(|r| self.is_for(r.support, &r.positions)), "requests for other points");
        let mut reports = Vec::with_capacity(targets.len());
        let mut named: Vec<Vec<Channels>> = Vec::with_capacity(targets.len());
        let mut lent = Vec::with_capacity(targets.len());
        for t in targets.iter_mut() {
            let before = t.grid.len();
            let mut missing: Vec<BlockKey> = self.keys.iter().copied().filter(|k| !t.grid.contains(*k)).collect();
            missing.sort_unstable();
            for k in missing {
                t.grid.slot_or_insert(k);
            }
            reports.push(IntegrateReport {
                pairs: self.order.len(),
                blocks_touched: blocks,
                blocks_created: t.grid.len() - before,
            });
            let channels = block_channels(t.grid.channels(), t.request, blocks, points_of);
            let pairs: Vec<(u32, u32)> = self
                .keys
                .iter()
                .zip(&channels)
                .flat_map(|(k, named)| {
                    let slot = t.grid.slot(*k).expect("allocated above");
                    named.iter().map(move |&c| (slot, c))
                })
                .collect();
            named.push(channels);
            lent.push(t.grid.planes_mut(&pairs));
        }
        // All lent planes in job order: block after block, target after target.
        let mut planes: Vec<&mut [f32]> = if lent.len() == 1 {
            lent.pop().expect("one target")
        } else {
            let mut per_target: Vec<_> = lent.into_iter().map(|l| l.into_iter()).collect();
            let mut all = Vec::new();
            for b in 0..blocks {
                for (it, named) in per_target.iter_mut().zip(&named) {
                    all.extend(it.by_ref().take(named[b].len()));
                }
            }
            all
        };
        let mut jobs: Vec<BlockJob> = Vec::with_capacity(blocks);
        let mut rest: &mut [&mut [f32]] = &mut planes;
        for b in 0..blocks {
            let count = named.iter().map(|n| n[b].len()).sum();
            let (mine, tail) = std::mem::take(&mut rest).split_at_mut(count);
            rest = tail;
            jobs.push(BlockJob { block: b, named: named.iter().map(|n| &n[b]).collect(), planes: mine });
        }
        let reach = Reach::new(geometry, table);
        jobs.par_chunks_mut(FOLD_CHUNK).for_each(|chunk| {
            for j in 0..chunk.len() {
                if let Some(next) = chunk.get(j + 1) {
                    prefetch_planes(next.planes);
                }
                let job = &mut chunk[j];
                self.fold_block(job, points_of(job.block), &reach, table, &requests);
            }
        });
        reports
    }

    /// Folds planned block `job.block`'s points into its planes.
    fn fold_block(
        &self,
        job: &mut BlockJob,
        points: &[u32],
        reach: &Reach,
        table: &KernelTable,
        requests: &[&FoldRequest],
    ) {
        let fold = Fold {
            reach,
            block: self.keys[job.block].coord(),
            positions: &self.positions,
            reach_ranges: &self.reach_ranges,
        };
        match table.direct() {
            Some(kernel) => {
                let weight = |d2| kernel.weight_la3dm_sq(d2);
                fold.run(job, points, requests, weight, |d2: [f32; 4]| d2.map(weight))
            }
            None => fold.run(job, points, requests, |d2| table.interpolate(d2), |d2| table.interpolate4(d2)),
        }
    }
}

/// The channels named by each planned block's points in `request`, ascending.
fn block_channels<'p>(
    channels: usize,
    request: &FoldRequest,
    blocks: usize,
    points_of: impl Fn(usize) -> &'p [u32] + Sync,
) -> Vec<Channels> {
    if channels <= 64 {
        // One bit per channel: a block's channels are the union of its points' masks.
        let masks: Vec<u64> = (0..request.positions.len())
            .into_par_iter()
            .map(|i| {
                request.terms_of(i).iter().fold(0u64, |m, &(c, _)| {
                    assert!((c as usize) < channels, "evidence names channel {c} of a layer with {channels}");
                    m | 1 << c
                })
            })
            .collect();
        (0..blocks)
            .into_par_iter()
            .map(|b| {
                let mut m = points_of(b).iter().fold(0u64, |m, &i| m | masks[i as usize]);
                let mut named = Channels::new();
                while m != 0 {
                    named.push(m.trailing_zeros());
                    m &= m - 1;
                }
                named
            })
            .collect()
    } else {
        (0..blocks)
            .into_par_iter()
            .map(|b| {
                let mut named = Channels::new();
                for &i in points_of(b) {
                    for &(c, _) in request.terms_of(i as usize) {
                        if !named.contains(&c) {
                            named.push(c);
                        }
                    }
                }
                named.sort_unstable();
                named
            })
            .collect()
    }
}

/// The channels a block's points name, ascending; a block usually gets a few.
type Channels = SmallVec<[u32; 4]>;

/// A grid and the request to fold into it.
pub struct FoldTarget<'a> {
    pub grid: &'a mut LayerGrid,
    pub request: &'a FoldRequest,
}

/// One block's share of a fold: per target the channels its points name, and
/// their planes, target after target.
struct BlockJob<'g, 'n> {
    block: usize,
    named: SmallVec<[&'n Channels; 2]>,
    planes: &'g mut [&'g mut [f32]],
}

/// The plans made while one scan is folded, for the folds that come after.
#[derive(Default)]
pub struct PlanCache {
    plans: Vec<Plan>,
}

impl PlanCache {
    /// A plan of this scan for these points: one made already, one narrowed from
    /// a plan of more points, or a new one (allocating its blocks in `grid`).
    pub fn plan_for(
        &mut self,
        grid: &mut LayerGrid,
        geometry: &Geometry,
        table: &KernelTable,
        support: Support,
        positions: &[[f32; 3]],
    ) -> &Plan {
        if let Some(at) = self.plans.iter().position(|p| p.is_for(support, positions)) {
            return &self.plans[at];
        }
        let plan = match self.plans.iter().find_map(|p| p.restricted(support, positions)) {
            Some(narrowed) => narrowed,
            None => Plan::new(grid, geometry, table, support, positions),
        };
        self.plans.push(plan);
        self.plans.last().expect("just pushed")
    }
}

/// Blocks per sequential run of the fold (one task), so the next block's
/// statistics can be fetched while the current one is folded.
const FOLD_CHUNK: usize = 16;

/// Asks the cache for a block's planes: the map is far larger than the caches.
fn prefetch_planes(planes: &[&mut [f32]]) {
    #[cfg(target_arch = "x86_64")]
    for line in planes.iter().flat_map(|p| p.chunks(16)) {
        // SAFETY: a prefetch is only a hint and reads nothing; the address is inside a plane.
        unsafe { std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(line.as_ptr().cast()) };
    }
}

/// Up to this many blocks in the grid per pair, pairs are grouped by a
/// counting sort over every slot of the grid (one pass); beyond, by a radix
/// sort of the pairs (a pass per 8 bits of slot), so a scan into a map far
/// larger than itself costs what the scan does.
const COUNTING_BLOCKS_PER_PAIR: usize = 4;

/// The chunks' `(slot, point)` words grouped by slot, in slot order, points in
/// index order: the slots that have points, where each slot's points start
/// (and the end), and the points.
fn group_by_slot(
    chunks: &[ChunkPairs],
    pairs: usize,
    index_bits: u32,
    blocks: usize,
) -> (Vec<u32>, Vec<u32>, Vec<u32>) {
    let mask = (1u64 << index_bits) - 1;
    let per_part = chunks.len().div_ceil(rayon::current_num_threads().clamp(1, 8)).max(1);
    let parts: Vec<&[ChunkPairs]> = chunks.chunks(per_part).collect();
    fn words_of<'a>(part: &&'a [ChunkPairs]) -> impl Iterator<Item = u64> + 'a {
        part.iter().flat_map(|c| c.pairs.iter().copied())
    }
    if blocks <= COUNTING_BLOCKS_PER_PAIR * pairs.max(1) {
        let mut order = vec![0u32; pairs];
        let split = |w: u64| ((w >> index_bits) as usize, (w & mask) as u32);
        let start = scatter_by_bucket(&parts, blocks, |part| words_of(part).map(split), &mut order);
        let slots: Vec<u32> = (0..blocks as u32).filter(|&s| start[s as usize + 1] > start[s as usize]).collect();
        let mut group_start = Vec::with_capacity(slots.len() + 1);
        group_start.push(0);
        group_start.extend(slots.iter().map(|&s| start[s as usize + 1] as u32));
        (slots, group_start, order)
    } else {
        let slot_bits = bits(blocks.saturating_sub(1) as u64).max(1);
        let words = sort_words(&parts, words_of, pairs, index_bits, index_bits + slot_bits);
        let slot_of = |j: usize| (words[j] >> index_bits) as u32;
        let starts = run_starts(words.len(), slot_of);
        (
            starts[..starts.len() - 1].iter().map(|&j| slot_of(j)).collect(),
            starts.iter().map(|&j| j as u32).collect(),
            words.par_iter().map(|w| (w & mask) as u32).collect(),
        )
    }
}

/// Slot of a block that is not allocated yet.
const MISSING: u32 = u32::MAX;

/// A point of a plan that a narrowed plan leaves out.
const NOT_KEPT: u32 = u32::MAX;

/// A run of a narrowed plan's blocks: `(key, points kept)` for each block that
/// keeps any, and those points, block after block.
type NarrowedBlocks = (Vec<(BlockKey, u32)>, Vec<u32>);

/// Blocks per task when a plan is narrowed.
const RESTRICT_CHUNK: usize = 512;

/// One chunk of points' (slot, point) words, and where a slot is [`MISSING`], with its key.
struct ChunkPairs {
    pairs: Vec<u64>,
    missing: Vec<(usize, BlockKey)>,
}

/// Slots of recently seen blocks: neighbouring points (the voxel order of a
/// scan) reach mostly the same blocks, so most lookups skip the hash map.
struct SlotCache {
    entries: [(BlockKey, u32); SlotCache::SIZE],
}

impl Default for SlotCache {
    fn default() -> Self {
        SlotCache { entries: [(BlockKey(u64::MAX), MISSING); SlotCache::SIZE] }
    }
}

impl SlotCache {
    const SIZE: usize = 64;

    #[inline]
    fn slot(&mut self, grid: &LayerGrid, key: BlockKey) -> u32 {
        let e = &mut self.entries[(key.0.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 58) as usize];
        if e.0 == key {
            return e.1;
        }
        let slot = grid.slot(key).unwrap_or(MISSING);
        if slot != MISSING {
            *e = (key, slot);
        }
        slot
    }
}

/// Where a block job's points' terms go: target `r`'s planes start at
/// `offsets[r]` among the job's, in the order of `named[r]`.
struct TermPlanes<'a, 'n> {
    requests: &'a [&'a FoldRequest],
    named: &'a [&'n Channels],
    offsets: &'a [usize],
}

impl TermPlanes<'_, '_> {
    /// Point `i`'s terms over every target, each with its plane among the job's.
    #[inline(always)]
    fn write(&self, i: usize, out: &mut [(usize, f32)]) {
        let mut k = 0;
        for (r, q) in self.requests.iter().enumerate() {
            for &(c, v) in q.terms_of(i) {
                let plane = self.named[r].iter().position(|&n| n == c).expect("named channel");
                out[k] = (self.offsets[r] + plane, v);
                k += 1;
            }
        }
    }
}

/// Each point's terms with their planes among a block job's.
trait PointTerms {
    type Terms: AsRef<[(usize, f32)]>;
    fn of(&self, point: usize) -> Self::Terms;
}

/// Exactly `N` terms per point, in an array.
struct Fixed<'a, const N: usize>(&'a TermPlanes<'a, 'a>);

impl<const N: usize> PointTerms for Fixed<'_, N> {
    type Terms = [(usize, f32); N];

    #[inline(always)]
    fn of(&self, point: usize) -> Self::Terms {
        let mut out = [(0, 0.0); N];
        self.0.write(point, &mut out);
        out
    }
}

/// Any number of terms per point.
struct AnyCount<'a>(&'a TermPlanes<'a, 'a>, usize);

impl PointTerms for AnyCount<'_> {
    type Terms = SmallVec<[(usize, f32); 8]>;

    #[inline(always)]
    fn of(&self, point: usize) -> Self::Terms {
        let mut out = smallvec::smallvec![(0, 0.0); self.1];
        self.0.write(point, &mut out);
        out
    }
}

/// One block's share of an integration.
struct Fold<'a> {
    reach: &'a Reach<'a>,
    block: BlockCoord,
    positions: &'a [[f32; 3]],
    reach_ranges: &'a [[(i32, i32); 3]],
}

impl Fold<'_> {
    /// Adds the evidence of `points` to the job's planes; `weight(d²)` is the
    /// kernel, chosen once per block rather than per cell, and `weight_row` the
    /// same for a whole row.
    fn run(
        &self,
        job: &mut BlockJob,
        points: &[u32],
        requests: &[&FoldRequest],
        weight: impl Fn(f32) -> f32,
        weight_row: impl Fn([f32; WHOLE_ROW]) -> [f32; WHOLE_ROW],
    ) {
        let mut offsets: SmallVec<[usize; 2]> = SmallVec::new();
        job.named.iter().fold(0, |at, n| {
            offsets.push(at);
            at + n.len()
        });
        let resolve = TermPlanes { requests, named: &job.named, offsets: &offsets };
        let planes = &mut *job.planes;
        // A fixed term count (the usual case) lets the compiler unroll the term loop.
        match requests.iter().map(|q| q.stride).sum::<usize>() {
            1 => self.add(planes, points, Fixed::<1>(&resolve), weight, weight_row),
            2 => self.add(planes, points, Fixed::<2>(&resolve), weight, weight_row),
            3 => self.add(planes, points, Fixed::<3>(&resolve), weight, weight_row),
            4 => self.add(planes, points, Fixed::<4>(&resolve), weight, weight_row),
            n => self.add(planes, points, AnyCount(&resolve, n), weight, weight_row),
        }
    }

    fn add(
        &self,
        planes: &mut [&mut [f32]],
        points: &[u32],
        terms_of: impl PointTerms,
        weight: impl Fn(f32) -> f32,
        weight_row: impl Fn([f32; WHOLE_ROW]) -> [f32; WHOLE_ROW],
    ) {
        let geometry = self.reach.geometry;
        let n = geometry.cells_per_axis();
        let nu = n as usize;
        let first = geometry.first_cell(self.block);
        let mut centres = [[0f32; MAX_N]; 3];
        for a in 0..3 {
            for l in 0..nu {
                centres[a][l] = geometry.center_f32(first[a] + l as i32);
            }
        }
        let ell_sq = self.reach.table.support_sq();
        // Squared offsets from the point to the block's cell centres, per axis.
        let mut sq = [[0f32; MAX_N]; 3];
        for &i in points {
            let i = i as usize;
            let p = self.positions[i];
            let mut range = [(0usize, 0usize); 3];
            let mut empty = false;
            for a in 0..3 {
                let (lo, hi) = self.reach_ranges[i][a];
                let (lo, hi) = ((lo - first[a]).max(0), (hi - first[a]).min(n - 1));
                empty |= lo > hi;
                range[a] = (lo.max(0) as usize, hi.max(0) as usize + 1);
            }
            if empty {
                continue;
            }
            for a in 0..3 {
                // Whole rows (below) read every offset: fixed-length loops the compiler vectorises.
                let (fl, fh) = if nu == WHOLE_ROW { (0, WHOLE_ROW) } else { range[a] };
                for l in fl..fh {
                    let d = centres[a][l] - p[a];
                    sq[a][l] = d * d;
                }
            }
            let terms = terms_of.of(i);
            let [(xl, xh), (yl, yh), (zl, zh)] = range;
            for lz in zl..zh {
                let z2 = sq[2][lz];
                if z2 >= ell_sq {
                    continue;
                }
                for ly in yl..yh {
                    // The association of `dist_sq`: (dz² + dy²) + dx². Rows beyond the
                    // support are skipped; inside a row no test: `weight` is 0 outside
                    // the support and adding 0 is exact.
                    let zy = z2 + sq[1][ly];
                    if zy >= ell_sq {
                        continue;
                    }
                    let row = ly * nu + lz * nu * nu;
                    if nu == WHOLE_ROW {
                        let sqx: &[f32; WHOLE_ROW] = sq[0][..WHOLE_ROW].try_into().expect("one row");
                        let k = weight_row(std::array::from_fn(|l| zy + sqx[l]));
                        for &(plane, value) in terms.as_ref() {
                            let sums = &mut planes[plane][row..][..WHOLE_ROW];
                            for l in 0..WHOLE_ROW {
                                sums[l] += k[l] * value;
                            }
                        }
                    } else {
                        for lx in xl..xh {
                            let k = weight(zy + sq[0][lx]);
                            for &(plane, value) in terms.as_ref() {
                                planes[plane][row + lx] += k * value;
                            }
                        }
                    }
                }
            }
        }
    }
}
