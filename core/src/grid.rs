//! Block storage of one layer: a hash map of blocks; a block's statistics are
//! `channels` planes of `cells_per_block` values (no per-cell allocation).
//!
//! Planes are allocated only for the channels a block has received evidence
//! for; an absent plane reads as zeros. A scan usually brings a block two or
//! three of the twenty classes of a semantic layer, so the map holds a few
//! planes per block, not all of them, and four cells of a plane's row are one
//! vector. A cell's statistics are gathered on read.
//!
//! Planes live in large zeroed arenas, advised to use huge pages where the OS
//! has them: a map grows by a few page faults per arena instead of one per
//! 4 KiB.

use memmap2::MmapMut;
use rustc_hash::FxHashMap;
use smallvec::SmallVec;

use crate::geometry::BlockKey;

/// Arena size: a multiple of the 2 MiB huge page, so the whole arena can use them.
const ARENA_BYTES: usize = 4 << 20;
const HUGE_PAGE: usize = 2 << 20;

/// A block's channel without a plane: its statistics are all zero.
const NO_PLANE: u32 = u32::MAX;

/// One zeroed anonymous mapping holding `planes_per_arena` planes.
struct Arena(MmapMut);

impl Arena {
    fn new(bytes: usize) -> Self {
        let map = MmapMut::map_anon(bytes).unwrap_or_else(|e| panic!("cannot map {bytes} bytes for map blocks: {e}"));
        #[cfg(target_os = "linux")]
        {
            // Only a hint: without transparent huge pages the arena uses ordinary pages.
            let _ = map.advise(memmap2::Advice::HugePage);
        }
        Arena(map)
    }

    fn floats(&self) -> &[f32] {
        bytemuck::cast_slice(&self.0)
    }

    fn floats_mut(&mut self) -> &mut [f32] {
        bytemuck::cast_slice_mut(&mut self.0)
    }
}

/// One cell's statistics, one value per channel (inline up to 24 channels).
pub type CellStats = SmallVec<[f32; 24]>;

/// Read access to one block's statistics.
#[derive(Clone, Copy)]
pub struct BlockStats<'a> {
    grid: &'a LayerGrid,
    /// Plane id per channel.
    planes: &'a [u32],
}

impl std::fmt::Debug for BlockStats<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BlockStats").field("planes", &self.planes).finish()
    }
}

impl<'a> BlockStats<'a> {
    pub fn channels(&self) -> usize {
        self.planes.len()
    }

    /// Channel `channel` of cell `cell`.
    #[inline]
    pub fn get(&self, cell: usize, channel: usize) -> f32 {
        self.plane(channel)[cell]
    }

    /// All channels of one cell.
    pub fn cell(&self, cell: usize) -> CellStats {
        let mut stats = CellStats::from_elem(0.0, self.planes.len());
        for (s, &p) in stats.iter_mut().zip(self.planes) {
            if p != NO_PLANE {
                *s = self.grid.plane_data(p)[cell];
            }
        }
        stats
    }

    /// Every cell's statistics, by linear index.
    pub fn cells(&self) -> impl Iterator<Item = CellStats> + 'a {
        // Each plane is found once for the whole block, not once per cell.
        let planes: SmallVec<[&'a [f32]; 24]> = (0..self.planes.len()).map(|c| self.plane(c)).collect();
        (0..self.grid.cells_per_block).map(move |i| {
            let mut stats = CellStats::from_elem(0.0, planes.len());
            for (s, p) in stats.iter_mut().zip(&planes) {
                *s = p[i];
            }
            stats
        })
    }

    /// One channel of every cell (zeros if the block has no evidence for it).
    #[inline]
    pub fn plane(&self, channel: usize) -> &'a [f32] {
        match self.planes[channel] {
            NO_PLANE => &self.grid.zeros,
            p => self.grid.plane_data(p),
        }
    }

    /// Whether the block holds a plane for `channel` (else it reads as zeros).
    pub fn has_plane(&self, channel: usize) -> bool {
        self.planes[channel] != NO_PLANE
    }
}

/// The statistics of one layer over all its blocks.
pub struct LayerGrid {
    channels: usize,
    cells_per_block: usize,
    index: FxHashMap<BlockKey, u32>,
    keys: Vec<BlockKey>,
    /// Plane id of channel `c` of slot `s` at `s·channels + c`, or [`NO_PLANE`].
    /// Each id appears once: planes are never shared.
    plane_of: Vec<u32>,
    arenas: Vec<Arena>,
    planes_per_arena: usize,
    /// Plane ids handed out, including the freed ones.
    plane_count: usize,
    /// Planes of removed blocks, zeroed, for reuse.
    free: Vec<u32>,
    zeros: Box<[f32]>,
}

impl std::fmt::Debug for LayerGrid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LayerGrid")
            .field("channels", &self.channels)
            .field("cells_per_block", &self.cells_per_block)
            .field("blocks", &self.keys.len())
            .field("planes", &self.plane_count)
            .finish()
    }
}

impl LayerGrid {
    pub fn new(channels: usize, cells_per_block: usize) -> Self {
        let plane_bytes = (cells_per_block * 4).max(4);
        LayerGrid {
            channels,
            cells_per_block,
            index: FxHashMap::default(),
            keys: Vec::new(),
            plane_of: Vec::new(),
            arenas: Vec::new(),
            planes_per_arena: (ARENA_BYTES / plane_bytes).max(1),
            plane_count: 0,
            free: Vec::new(),
            zeros: vec![0.0; cells_per_block].into_boxed_slice(),
        }
    }

    pub fn channels(&self) -> usize {
        self.channels
    }

    pub fn cells_per_block(&self) -> usize {
        self.cells_per_block
    }

    fn arena_bytes(&self) -> usize {
        (self.planes_per_arena * self.cells_per_block * 4).next_multiple_of(HUGE_PAGE)
    }

    /// Number of allocated blocks.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// Number of allocated planes over all blocks.
    pub fn planes(&self) -> usize {
        self.plane_count - self.free.len()
    }

    pub fn contains(&self, key: BlockKey) -> bool {
        self.index.contains_key(&key)
    }

    /// The slot of an allocated block.
    pub fn slot(&self, key: BlockKey) -> Option<u32> {
        self.index.get(&key).copied()
    }

    /// The arena of a plane and its floats there.
    fn place(&self, plane: u32) -> (usize, std::ops::Range<usize>) {
        let (arena, i) = (plane as usize / self.planes_per_arena, plane as usize % self.planes_per_arena);
        (arena, i * self.cells_per_block..(i + 1) * self.cells_per_block)
    }

    fn plane_data(&self, plane: u32) -> &[f32] {
        let (arena, floats) = self.place(plane);
        &self.arenas[arena].floats()[floats]
    }

    fn slot_planes(&self, slot: u32) -> &[u32] {
        &self.plane_of[slot as usize * self.channels..(slot as usize + 1) * self.channels]
    }

    fn stats_of_slot(&self, slot: u32) -> BlockStats<'_> {
        BlockStats { grid: self, planes: self.slot_planes(slot) }
    }

    /// A block's statistics.
    pub fn block(&self, key: BlockKey) -> Option<BlockStats<'_>> {
        self.index.get(&key).map(|&s| self.stats_of_slot(s))
    }

    /// One cell's statistics.
    pub fn cell(&self, key: BlockKey, local: usize) -> Option<CellStats> {
        self.block(key).map(|b| b.cell(local))
    }

    /// The slot of a block, allocating an empty (all-zero) one if absent.
    pub fn slot_or_insert(&mut self, key: BlockKey) -> u32 {
        if let Some(&s) = self.index.get(&key) {
            return s;
        }
        let s = self.keys.len() as u32;
        self.index.insert(key, s);
        self.keys.push(key);
        self.plane_of.resize(self.plane_of.len() + self.channels, NO_PLANE);
        s
    }

    /// Removes a block; its planes are zeroed and reused by later blocks. The
    /// last slot's block takes its slot.
    pub fn remove(&mut self, key: BlockKey) -> bool {
        let Some(slot) = self.index.remove(&key) else { return false };
        let (slot, ch) = (slot as usize, self.channels);
        for c in 0..ch {
            let p = self.plane_of[slot * ch + c];
            if p != NO_PLANE {
                let (arena, floats) = self.place(p);
                self.arenas[arena].floats_mut()[floats].fill(0.0);
                self.free.push(p);
            }
        }
        let last = self.keys.len() - 1;
        if slot != last {
            let moved = self.keys[last];
            self.keys[slot] = moved;
            self.plane_of.copy_within(last * ch..(last + 1) * ch, slot * ch);
            self.index.insert(moved, slot as u32);
        }
        self.keys.pop();
        self.plane_of.truncate(last * ch);
        true
    }

    pub fn key_of_slot(&self, slot: u32) -> BlockKey {
        self.keys[slot as usize]
    }

    /// The plane id of a block's channel, allocating a zeroed plane if absent.
    fn plane_or_insert(&mut self, slot: u32, channel: usize) -> u32 {
        assert!(channel < self.channels, "channel {channel} of a grid with {} channels", self.channels);
        let at = slot as usize * self.channels + channel;
        if self.plane_of[at] == NO_PLANE {
            if let Some(p) = self.free.pop() {
                self.plane_of[at] = p;
                return p;
            }
            if self.plane_count == self.arenas.len() * self.planes_per_arena {
                self.arenas.push(Arena::new(self.arena_bytes()));
            }
            self.plane_of[at] = self.plane_count as u32;
            self.plane_count += 1;
        }
        self.plane_of[at]
    }

    /// One channel of a block's cells, for writing (allocated if absent).
    pub fn plane_mut(&mut self, slot: u32, channel: usize) -> &mut [f32] {
        let plane = self.plane_or_insert(slot, channel);
        let (arena, floats) = self.place(plane);
        &mut self.arenas[arena].floats_mut()[floats]
    }

    /// Mutable planes for `(slot, channel)` pairs, in that order, allocating
    /// the missing ones in that order (so plane ids are deterministic).
    ///
    /// # Panics
    /// If a pair is repeated (two mutable views of one plane).
    pub fn planes_mut(&mut self, pairs: &[(u32, u32)]) -> Vec<&mut [f32]> {
        let ids: Vec<u32> = pairs.iter().map(|&(s, c)| self.plane_or_insert(s, c as usize)).collect();
        let mut taken = vec![0u64; self.plane_count.div_ceil(64)];
        for &p in &ids {
            let (word, bit) = (p as usize / 64, 1u64 << (p % 64));
            assert!(taken[word] & bit == 0, "plane {p} requested twice");
            taken[word] |= bit;
        }
        let bases: Vec<*mut f32> = self.arenas.iter_mut().map(|a| a.floats_mut().as_mut_ptr()).collect();
        ids.iter()
            .map(|&p| {
                let (arena, floats) = self.place(p);
                // SAFETY: `floats` lies inside arena `arena` (arenas hold
                // `planes_per_arena` planes); the ids are distinct (checked above), so
                // the slices are disjoint; they borrow `self` mutably for their lifetime.
                unsafe { std::slice::from_raw_parts_mut(bases[arena].add(floats.start), floats.len()) }
            })
            .collect()
    }

    /// Blocks in slot order (insertion order until a block is removed).
    pub fn iter(&self) -> impl Iterator<Item = (BlockKey, BlockStats<'_>)> {
        self.keys.iter().enumerate().map(move |(s, &k)| (k, self.stats_of_slot(s as u32)))
    }

    /// Block keys in ascending order (the canonical order of map files).
    pub fn sorted_keys(&self) -> Vec<BlockKey> {
        let mut k = self.keys.clone();
        k.sort_unstable();
        k
    }

    /// Adds another grid's statistics cell by cell (BKI posteriors add).
    pub fn add(&mut self, other: &LayerGrid) {
        assert_eq!(self.channels, other.channels);
        assert_eq!(self.cells_per_block, other.cells_per_block);
        for key in other.sorted_keys() {
            let src = other.block(key).expect("key listed by the grid");
            let slot = self.slot_or_insert(key);
            for c in (0..self.channels).filter(|&c| src.has_plane(c)) {
                for (d, s) in self.plane_mut(slot, c).iter_mut().zip(src.plane(c)) {
                    *d += *s;
                }
            }
        }
    }

    /// Bytes held by the allocated planes, the plane tables and the index. The
    /// last arena's unused tail (under 4 MiB per layer) is not counted: it is
    /// only reserved address space until planes are placed there.
    pub fn memory_bytes(&self) -> usize {
        let index = self.index.capacity() * (std::mem::size_of::<(BlockKey, u32)>() + 1);
        self.keys.capacity() * 8 + self.plane_of.capacity() * 4 + self.planes() * self.cells_per_block * 4 + index
    }
}

impl Clone for LayerGrid {
    fn clone(&self) -> Self {
        // Same slot order as the original.
        let mut copy = LayerGrid::new(self.channels, self.cells_per_block);
        for (key, src) in self.iter() {
            let slot = copy.slot_or_insert(key);
            for c in (0..self.channels).filter(|&c| src.has_plane(c)) {
                copy.plane_mut(slot, c).copy_from_slice(src.plane(c));
            }
        }
        copy
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn removed_blocks_free_their_planes_for_the_next_and_keep_the_others() {
        let mut g = LayerGrid::new(2, 8);
        for k in 1..=3u64 {
            let s = g.slot_or_insert(BlockKey(k));
            g.plane_mut(s, 0)[0] = k as f32;
            g.plane_mut(s, 1)[7] = 10.0 * k as f32;
        }
        assert!(g.remove(BlockKey(1)) && !g.remove(BlockKey(1)));
        assert_eq!((g.len(), g.planes()), (2, 4));
        assert!(g.block(BlockKey(1)).is_none());
        // The last block took the freed slot, its values intact.
        assert_eq!(g.cell(BlockKey(3), 7).unwrap().as_slice(), &[0.0, 30.0]);
        assert_eq!(g.cell(BlockKey(2), 0).unwrap().as_slice(), &[2.0, 0.0]);
        // A new block reuses a freed plane, zeroed.
        let s = g.slot_or_insert(BlockKey(9));
        assert!(g.plane_mut(s, 1).iter().all(|&v| v == 0.0));
        assert_eq!(g.planes(), 5);
        assert_eq!(g.plane_count, 6, "no plane beyond the six ever used");
        let mut keys = g.sorted_keys();
        keys.dedup();
        assert_eq!(keys, vec![BlockKey(2), BlockKey(3), BlockKey(9)]);
    }

    #[test]
    fn blocks_are_allocated_once_and_planes_on_demand() {
        let mut g = LayerGrid::new(3, 8);
        let a = g.slot_or_insert(BlockKey(7));
        let b = g.slot_or_insert(BlockKey(2));
        assert_eq!(g.slot_or_insert(BlockKey(7)), a);
        assert_eq!((g.len(), g.planes()), (2, 0));
        assert_eq!(g.cell(BlockKey(2), 1).unwrap().as_slice(), &[0.0, 0.0, 0.0]);
        g.plane_mut(b, 2)[1] = 1.5;
        assert_eq!(g.planes(), 1);
        assert_eq!(g.cell(BlockKey(2), 1).unwrap().as_slice(), &[0.0, 0.0, 1.5]);
        let block = g.block(BlockKey(2)).unwrap();
        assert_eq!(block.plane(2)[1], 1.5);
        assert!(block.has_plane(2) && !block.has_plane(0));
        assert_eq!(g.sorted_keys(), vec![BlockKey(2), BlockKey(7)]);
        let planes = g.planes_mut(&[(a, 0), (b, 2)]);
        assert_eq!(planes.len(), 2);
        assert_eq!(planes[1][1], 1.5);
        assert_eq!(g.planes(), 2);
    }

    #[test]
    #[should_panic(expected = "requested twice")]
    fn one_plane_is_never_lent_twice() {
        let mut g = LayerGrid::new(2, 8);
        let s = g.slot_or_insert(BlockKey(1));
        g.planes_mut(&[(s, 1), (s, 1)]);
    }

    #[test]
    fn planes_span_several_arenas() {
        // 4 MiB arenas of 1 MiB planes: the fifth plane opens a second arena.
        let cells = 1 << 18;
        let mut g = LayerGrid::new(1, cells);
        let pairs: Vec<(u32, u32)> = (0..5).map(|k| (g.slot_or_insert(BlockKey(k)), 0)).collect();
        for (i, p) in g.planes_mut(&pairs).into_iter().enumerate() {
            p[cells - 1] = i as f32;
        }
        assert_eq!(g.cell(BlockKey(4), cells - 1).unwrap()[0], 4.0);
        assert_eq!(g.clone().cell(BlockKey(3), cells - 1).unwrap()[0], 3.0);
    }

    #[test]
    fn grids_add_cellwise() {
        let mut a = LayerGrid::new(1, 2);
        let s = a.slot_or_insert(BlockKey(1));
        a.plane_mut(s, 0)[0] = 1.0;
        let mut b = LayerGrid::new(1, 2);
        let s = b.slot_or_insert(BlockKey(1));
        b.plane_mut(s, 0)[0] = 2.0;
        let s = b.slot_or_insert(BlockKey(9));
        b.plane_mut(s, 0)[1] = 4.0;
        a.add(&b);
        assert_eq!(a.block(BlockKey(1)).unwrap().plane(0), &[3.0, 0.0]);
        assert_eq!(a.block(BlockKey(9)).unwrap().plane(0), &[0.0, 4.0]);
    }
}
