//! Plans: a fold's (block, point) pairs, grouped by block, made once per point
//! set and scan and shared by the folds of those points.

use rayon::prelude::*;

use super::folds::{same_point, same_positions};
use super::reach::Reach;
use super::Support;
use crate::geometry::{BlockKey, Geometry};
use crate::grid::LayerGrid;
use crate::kernel::KernelTable;
use crate::radix::{bits, run_starts, scatter_by_bucket, sort_words};

/// Points per parallel task when generating pairs.
const CHUNK: usize = 2048;

/// The part of an integration that depends only on the training points: the
/// blocks they reach and, per block, its points in index order. Layers that
/// fold the same points in one scan share it (see [`PlanCache`]).
pub struct Plan {
    pub(super) support: Support,
    pub(super) positions: Vec<[f32; 3]>,
    /// Target blocks; block `b`'s points are `order[start[b]..start[b + 1]]`.
    pub(super) keys: Vec<BlockKey>,
    pub(super) start: Vec<u32>,
    pub(super) order: Vec<u32>,
    /// Per point, the lattice range of cells its support may reach, per axis.
    pub(super) reach_ranges: Vec<[(i32, i32); 3]>,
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

    /// The blocks the plan's points reach.
    pub fn keys(&self) -> &[BlockKey] {
        &self.keys
    }

    /// (block, point) pairs of the plan.
    pub fn pairs(&self) -> usize {
        self.order.len()
    }

    /// Whether this plan is for exactly these points.
    pub fn is_for(&self, support: Support, positions: &[[f32; 3]]) -> bool {
        self.support == support && same_positions(&self.positions, positions)
    }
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
