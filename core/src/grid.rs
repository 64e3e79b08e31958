//! Block storage of one layer: a hash map of blocks, each a dense array of
//! `channels × cells_per_block` sufficient statistics (no per-cell allocation).
//!
//! A block is channel-major: channel `c` of all its cells is one contiguous
//! plane. A scan usually brings a block only a few classes, so its update
//! touches a few planes rather than every cell's whole record, and four cells
//! of a row are one vector. A cell's statistics are gathered on read.
//!
//! Blocks live in large zeroed arenas, advised to use huge pages where the OS
//! has them: a map grows by a few page faults per arena instead of one per
//! 4 KiB.

use memmap2::MmapMut;
use rustc_hash::FxHashMap;
use smallvec::SmallVec;

use crate::geometry::BlockKey;

/// Arena size: a multiple of the 2 MiB huge page, so the whole arena can use them.
const ARENA_BYTES: usize = 4 << 20;
const HUGE_PAGE: usize = 2 << 20;

/// One zeroed anonymous mapping holding `blocks_per_arena` blocks.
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
#[derive(Clone, Copy, Debug)]
pub struct BlockStats<'a> {
    data: &'a [f32],
    cells: usize,
}

impl<'a> BlockStats<'a> {
    pub fn channels(&self) -> usize {
        self.data.len() / self.cells
    }

    /// Channel `channel` of cell `cell`.
    #[inline]
    pub fn get(&self, cell: usize, channel: usize) -> f32 {
        self.data[channel * self.cells + cell]
    }

    /// All channels of one cell.
    pub fn cell(&self, cell: usize) -> CellStats {
        self.data.iter().skip(cell).step_by(self.cells).copied().collect()
    }

    /// Every cell's statistics, by linear index.
    pub fn cells(&self) -> impl Iterator<Item = CellStats> + 'a {
        let b = *self;
        (0..self.cells).map(move |i| b.cell(i))
    }

    /// One channel of every cell.
    pub fn plane(&self, channel: usize) -> &'a [f32] {
        &self.data[channel * self.cells..(channel + 1) * self.cells]
    }

    /// The raw channel-major values.
    pub fn raw(&self) -> &'a [f32] {
        self.data
    }
}

/// The statistics of one layer over all its blocks.
///
/// Channel `c` of cell `i` of a block is `data[c·cells_per_block + i]`.
pub struct LayerGrid {
    channels: usize,
    cells_per_block: usize,
    index: FxHashMap<BlockKey, u32>,
    keys: Vec<BlockKey>,
    arenas: Vec<Arena>,
    blocks_per_arena: usize,
}

impl std::fmt::Debug for LayerGrid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LayerGrid")
            .field("channels", &self.channels)
            .field("cells_per_block", &self.cells_per_block)
            .field("blocks", &self.keys.len())
            .finish()
    }
}

impl LayerGrid {
    pub fn new(channels: usize, cells_per_block: usize) -> Self {
        let block_bytes = (channels * cells_per_block * 4).max(4);
        LayerGrid {
            channels,
            cells_per_block,
            index: FxHashMap::default(),
            keys: Vec::new(),
            arenas: Vec::new(),
            blocks_per_arena: (ARENA_BYTES / block_bytes).max(1),
        }
    }

    pub fn channels(&self) -> usize {
        self.channels
    }

    pub fn cells_per_block(&self) -> usize {
        self.cells_per_block
    }

    fn block_len(&self) -> usize {
        self.cells_per_block * self.channels
    }

    fn arena_bytes(&self) -> usize {
        (self.blocks_per_arena * self.block_len() * 4).next_multiple_of(HUGE_PAGE)
    }

    /// Number of allocated blocks.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    pub fn contains(&self, key: BlockKey) -> bool {
        self.index.contains_key(&key)
    }

    /// The slot of an allocated block.
    pub fn slot(&self, key: BlockKey) -> Option<u32> {
        self.index.get(&key).copied()
    }

    fn slot_data(&self, slot: u32) -> &[f32] {
        let (arena, i) = (slot as usize / self.blocks_per_arena, slot as usize % self.blocks_per_arena);
        let n = self.block_len();
        &self.arenas[arena].floats()[i * n..(i + 1) * n]
    }

    /// A block's statistics.
    pub fn block(&self, key: BlockKey) -> Option<BlockStats<'_>> {
        self.index.get(&key).map(|&s| BlockStats { data: self.slot_data(s), cells: self.cells_per_block })
    }

    /// One cell's statistics.
    pub fn cell(&self, key: BlockKey, local: usize) -> Option<CellStats> {
        self.block(key).map(|b| b.cell(local))
    }

    /// The slot of a block, allocating a zeroed one if absent.
    pub fn slot_or_insert(&mut self, key: BlockKey) -> u32 {
        if let Some(&s) = self.index.get(&key) {
            return s;
        }
        let s = self.keys.len() as u32;
        if self.keys.len() == self.arenas.len() * self.blocks_per_arena {
            self.arenas.push(Arena::new(self.arena_bytes()));
        }
        self.index.insert(key, s);
        self.keys.push(key);
        s
    }

    pub fn key_of_slot(&self, slot: u32) -> BlockKey {
        self.keys[slot as usize]
    }

    /// A block's channel-major data.
    pub fn slot_data_mut(&mut self, slot: u32) -> &mut [f32] {
        let (arena, i) = (slot as usize / self.blocks_per_arena, slot as usize % self.blocks_per_arena);
        let n = self.block_len();
        &mut self.arenas[arena].floats_mut()[i * n..(i + 1) * n]
    }

    /// Mutable channel-major data of the given slots, which must be strictly increasing.
    pub fn slots_mut(&mut self, slots: &[u32]) -> Vec<&mut [f32]> {
        debug_assert!(slots.windows(2).all(|w| w[0] < w[1]));
        let (n, per_arena, len) = (self.block_len(), self.blocks_per_arena, self.keys.len());
        let blocks = self.arenas.iter_mut().flat_map(|a| a.floats_mut().chunks_exact_mut(n).take(per_arena)).take(len);
        let mut wanted = slots.iter().peekable();
        let mut out = Vec::with_capacity(slots.len());
        for (i, d) in blocks.enumerate() {
            match wanted.peek() {
                Some(&&s) if s as usize == i => {
                    out.push(d);
                    wanted.next();
                }
                Some(_) => {}
                None => break,
            }
        }
        out
    }

    /// Blocks in insertion order.
    pub fn iter(&self) -> impl Iterator<Item = (BlockKey, BlockStats<'_>)> {
        let cells = self.cells_per_block;
        self.keys.iter().enumerate().map(move |(s, &k)| (k, BlockStats { data: self.slot_data(s as u32), cells }))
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
            let src = other.block(key).expect("key listed by the grid").raw();
            let slot = self.slot_or_insert(key);
            for (d, s) in self.slot_data_mut(slot).iter_mut().zip(src) {
                *d += *s;
            }
        }
    }

    /// Bytes held by the allocated blocks' statistics and the index. The last
    /// arena's unused tail (under 4 MiB per layer) is not counted: it is only
    /// reserved address space until blocks are placed there.
    pub fn memory_bytes(&self) -> usize {
        let index = self.index.capacity() * (std::mem::size_of::<(BlockKey, u32)>() + 1);
        self.keys.capacity() * 8 + self.keys.len() * self.block_len() * 4 + index
    }
}

impl Clone for LayerGrid {
    fn clone(&self) -> Self {
        let mut copy = LayerGrid::new(self.channels, self.cells_per_block);
        for (key, data) in self.iter() {
            let slot = copy.slot_or_insert(key);
            copy.slot_data_mut(slot).copy_from_slice(data.raw());
        }
        copy
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_are_allocated_once_and_zeroed() {
        let mut g = LayerGrid::new(3, 8);
        let a = g.slot_or_insert(BlockKey(7));
        let b = g.slot_or_insert(BlockKey(2));
        assert_eq!(g.slot_or_insert(BlockKey(7)), a);
        assert_eq!(g.len(), 2);
        // Channel 2 of cell 1: channel-major.
        g.slot_data_mut(b)[2 * 8 + 1] = 1.5;
        assert_eq!(g.cell(BlockKey(2), 1).unwrap().as_slice(), &[0.0, 0.0, 1.5]);
        assert_eq!(g.block(BlockKey(2)).unwrap().plane(2)[1], 1.5);
        assert_eq!(g.sorted_keys(), vec![BlockKey(2), BlockKey(7)]);
        let views = g.slots_mut(&[0, 1]);
        assert_eq!(views.len(), 2);
    }

    #[test]
    fn grids_add_cellwise() {
        let mut a = LayerGrid::new(1, 2);
        let s = a.slot_or_insert(BlockKey(1));
        a.slot_data_mut(s)[0] = 1.0;
        let mut b = LayerGrid::new(1, 2);
        let s = b.slot_or_insert(BlockKey(1));
        b.slot_data_mut(s)[0] = 2.0;
        let s = b.slot_or_insert(BlockKey(9));
        b.slot_data_mut(s)[1] = 4.0;
        a.add(&b);
        assert_eq!(a.block(BlockKey(1)).unwrap().raw(), &[3.0, 0.0]);
        assert_eq!(a.block(BlockKey(9)).unwrap().raw(), &[0.0, 4.0]);
    }
}
