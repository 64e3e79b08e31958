//! Running a plan: each target grid lends the planes its planned blocks need,
//! then each block is folded by one task, its points in index order, a whole
//! row of cells at a time at the default block edge.

use rayon::prelude::*;
use smallvec::SmallVec;

use super::folds::{FoldRequest, FoldTarget};
use super::plan::Plan;
use super::reach::Reach;
use super::IntegrateReport;
use crate::geometry::{BlockCoord, BlockKey, Geometry};
use crate::kernel::KernelTable;

/// Largest block edge in cells (block_depth ≤ 8).
const MAX_N: usize = 128;
/// Blocks of this edge (block_depth 3, the default) are folded a whole row at
/// a time: a fixed trip count the compiler unrolls and vectorises; cells beyond
/// the support get `k = 0`.
const WHOLE_ROW: usize = 4;

impl Plan {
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

/// One block's share of a fold: per target the channels its points name, and
/// their planes, target after target.
struct BlockJob<'g, 'n> {
    block: usize,
    named: SmallVec<[&'n Channels; 2]>,
    planes: &'g mut [&'g mut [f32]],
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
