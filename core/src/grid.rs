//! Block storage of one layer: a hash map of blocks, each a dense array of
//! `cells_per_block × channels` sufficient statistics (no per-cell allocation).

use rustc_hash::FxHashMap;

use crate::geometry::BlockKey;

/// The statistics of one layer over all its blocks.
///
/// Cell `i` of a block occupies `data[i·channels .. (i+1)·channels]`.
#[derive(Clone, Debug)]
pub struct LayerGrid {
    channels: usize,
    cells_per_block: usize,
    index: FxHashMap<BlockKey, u32>,
    keys: Vec<BlockKey>,
    data: Vec<Box<[f32]>>,
}

impl LayerGrid {
    pub fn new(channels: usize, cells_per_block: usize) -> Self {
        LayerGrid { channels, cells_per_block, index: FxHashMap::default(), keys: Vec::new(), data: Vec::new() }
    }

    pub fn channels(&self) -> usize {
        self.channels
    }

    pub fn cells_per_block(&self) -> usize {
        self.cells_per_block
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

    /// A block's statistics.
    pub fn block(&self, key: BlockKey) -> Option<&[f32]> {
        self.index.get(&key).map(|&s| &*self.data[s as usize])
    }

    /// One cell's statistics.
    pub fn cell(&self, key: BlockKey, local: usize) -> Option<&[f32]> {
        let c = self.channels;
        self.block(key).map(|b| &b[local * c..(local + 1) * c])
    }

    /// The slot of a block, allocating a zeroed one if absent.
    pub fn slot_or_insert(&mut self, key: BlockKey) -> u32 {
        if let Some(&s) = self.index.get(&key) {
            return s;
        }
        let s = self.keys.len() as u32;
        self.index.insert(key, s);
        self.keys.push(key);
        self.data.push(vec![0.0; self.cells_per_block * self.channels].into_boxed_slice());
        s
    }

    pub fn key_of_slot(&self, slot: u32) -> BlockKey {
        self.keys[slot as usize]
    }

    pub fn slot_data_mut(&mut self, slot: u32) -> &mut [f32] {
        &mut self.data[slot as usize]
    }

    /// Mutable views of the given slots, which must be strictly increasing.
    pub fn slots_mut(&mut self, slots: &[u32]) -> Vec<&mut [f32]> {
        debug_assert!(slots.windows(2).all(|w| w[0] < w[1]));
        let mut wanted = slots.iter().peekable();
        let mut out = Vec::with_capacity(slots.len());
        for (i, d) in self.data.iter_mut().enumerate() {
            match wanted.peek() {
                Some(&&s) if s as usize == i => {
                    out.push(&mut **d);
                    wanted.next();
                }
                Some(_) => {}
                None => break,
            }
        }
        out
    }

    /// Blocks in insertion order.
    pub fn iter(&self) -> impl Iterator<Item = (BlockKey, &[f32])> {
        self.keys.iter().copied().zip(self.data.iter().map(|d| &**d))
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
            for (d, s) in self.data[slot as usize].iter_mut().zip(src) {
                *d += *s;
            }
        }
    }

    /// Heap bytes held by the statistics and the index.
    pub fn memory_bytes(&self) -> usize {
        let per_block = self.cells_per_block * self.channels * 4 + std::mem::size_of::<Box<[f32]>>();
        let index = self.index.capacity() * (std::mem::size_of::<(BlockKey, u32)>() + 1);
        self.keys.capacity() * 8 + self.data.len() * per_block + index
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
        g.slot_data_mut(b)[5] = 1.5;
        assert_eq!(g.cell(BlockKey(2), 1).unwrap(), &[0.0, 0.0, 1.5]);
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
        assert_eq!(a.block(BlockKey(1)).unwrap(), &[3.0, 0.0]);
        assert_eq!(a.block(BlockKey(9)).unwrap(), &[0.0, 4.0]);
    }
}
