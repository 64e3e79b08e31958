//! Bounded memory for long drives: blocks farther than a radius from the
//! sensor leave RAM for an append-only spill file and come back, bit for bit,
//! when a scan comes near them again (or are dropped, for a local map only).
//!
//! A block is spilled in the map file's block encoding, so a saved map
//! streams RAM and spill together in key order and equals the map of an
//! unbounded run. The spill file is anonymous (unlinked on creation): nothing
//! is left behind if the process dies.

use std::fs::File;
use std::os::unix::fs::FileExt;
use std::path::Path;

use rustc_hash::FxHashMap;
use serde::{Deserialize, Serialize};

use crate::bounded::KeepReport;
use crate::error::{MapError, Result};
use crate::geometry::{BlockKey, Geometry};

/// What happens to a block beyond the radius.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Evicted {
    /// Kept in the spill file and restored when the sensor returns.
    Spill,
    /// Forgotten: the map is a local map around the sensor.
    Drop,
}

/// Where a spilled block's bytes are.
#[derive(Clone, Copy, Debug)]
struct Record {
    offset: u64,
    len: u32,
}

/// The blocks of each layer that are out of RAM.
pub struct Spill {
    radius: f64,
    evicted: Evicted,
    file: Option<File>,
    end: u64,
    /// Per layer, the spilled blocks.
    index: Vec<FxHashMap<BlockKey, Record>>,
    /// Spilled blocks by tile (`TILE` blocks a side), for finding those near a point.
    tiles: FxHashMap<[i32; 3], Vec<(u16, BlockKey)>>,
    dropped: usize,
    /// Blocks moved out of and back into RAM so far.
    moves: KeepReport,
}

/// Tile edge in blocks.
const TILE: i32 = 16;

fn tile_of(key: BlockKey) -> [i32; 3] {
    key.coord().0.map(|v| v.div_euclid(TILE))
}

impl Spill {
    /// A store keeping blocks within `radius` m of the sensor in RAM (see
    /// `Map::bound_memory`); the spill file is made in `dir` (none for [`Evicted::Drop`]).
    pub fn new(radius: f64, evicted: Evicted, dir: &Path) -> Result<Spill> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(MapError::param("memory_radius", format!("must be a positive distance, got {radius}")));
        }
        let file = match evicted {
            Evicted::Spill => Some(tempfile::tempfile_in(dir).map_err(|e| MapError::File {
                path: dir.display().to_string(),
                reason: format!("cannot make the spill file of memory_radius: {e}"),
            })?),
            Evicted::Drop => None,
        };
        Ok(Spill {
            radius,
            evicted,
            file,
            end: 0,
            index: Vec::new(),
            tiles: FxHashMap::default(),
            dropped: 0,
            moves: KeepReport::default(),
        })
    }

    /// Forgets every spilled block (the map was reset); the file's space is reused.
    pub(crate) fn clear(&mut self) {
        self.index.iter_mut().for_each(FxHashMap::clear);
        self.tiles.clear();
        self.end = 0;
        self.dropped = 0;
    }

    /// Sizes the index for a map of `layers` layers.
    pub(crate) fn for_layers(&mut self, layers: usize) {
        self.index.resize_with(layers, FxHashMap::default);
    }

    pub fn radius(&self) -> f64 {
        self.radius
    }

    pub fn evicted(&self) -> Evicted {
        self.evicted
    }

    /// Blocks out of RAM (all layers), and blocks dropped so far.
    pub fn counts(&self) -> (usize, usize) {
        (self.index.iter().map(|i| i.len()).sum(), self.dropped)
    }

    /// Blocks moved out of RAM and back so far (all layers).
    pub fn moves(&self) -> KeepReport {
        self.moves
    }

    pub(crate) fn count(&mut self, moved: KeepReport) {
        self.moves.evicted += moved.evicted;
        self.moves.restored += moved.restored;
    }

    /// Bytes in the spill file (including blocks restored since).
    pub fn file_bytes(&self) -> u64 {
        self.end
    }

    /// Layer `layer`'s spilled blocks.
    pub fn len(&self, layer: usize) -> usize {
        self.index[layer].len()
    }

    /// Whether layer `layer`'s block `key` is spilled.
    pub fn holds(&self, layer: usize, key: BlockKey) -> bool {
        self.index[layer].contains_key(&key)
    }

    /// Layer `layer`'s spilled keys (any order).
    pub fn keys(&self, layer: usize) -> impl Iterator<Item = BlockKey> + '_ {
        self.index[layer].keys().copied()
    }

    /// Stores an encoded block (or drops it).
    pub(crate) fn put(&mut self, layer: usize, key: BlockKey, bytes: &[u8]) -> Result<()> {
        let Some(file) = self.file.as_ref() else {
            self.dropped += 1;
            return Ok(());
        };
        file.write_all_at(bytes, self.end).map_err(spill_error)?;
        self.index[layer].insert(key, Record { offset: self.end, len: bytes.len() as u32 });
        self.tiles.entry(tile_of(key)).or_default().push((layer as u16, key));
        self.end += bytes.len() as u64;
        Ok(())
    }

    /// Reads a spilled block's bytes.
    pub fn read(&self, layer: usize, key: BlockKey) -> Result<Option<Vec<u8>>> {
        let (Some(record), Some(file)) = (self.index[layer].get(&key), self.file.as_ref()) else {
            return Ok(None);
        };
        // Positional reads: queries may read the spill from several threads at once.
        let mut bytes = vec![0u8; record.len as usize];
        file.read_exact_at(&mut bytes, record.offset).map_err(spill_error)?;
        Ok(Some(bytes))
    }

    /// Removes and returns the spilled blocks whose centre lies within the
    /// radius of `center`, per layer, in key order. Every block is read before
    /// any leaves the spill, so a failed read leaves the spill as it was.
    pub(crate) fn take_near(
        &mut self,
        center: [f64; 3],
        geometry: &Geometry,
    ) -> Result<Vec<(usize, BlockKey, Vec<u8>)>> {
        let span = (self.radius / (geometry.block_size() * TILE as f64)).ceil() as i32 + 1;
        let home = geometry.cell_of(center).map(|c| geometry.locate(c).0.key())?;
        let t = tile_of(home);
        let tiles: Vec<[i32; 3]> = (t[0] - span..=t[0] + span)
            .flat_map(|x| {
                (t[1] - span..=t[1] + span).flat_map(move |y| (t[2] - span..=t[2] + span).map(move |z| [x, y, z]))
            })
            .filter(|tile| self.tiles.contains_key(tile))
            .collect();
        let mut near: Vec<(usize, BlockKey)> = tiles
            .iter()
            .flat_map(|tile| &self.tiles[tile])
            .filter(|&&(_, key)| within(geometry, key, center, self.radius))
            .map(|&(layer, key)| (layer as usize, key))
            .collect();
        near.sort_unstable();
        let mut out = Vec::with_capacity(near.len());
        for (layer, key) in near {
            let bytes = self
                .read(layer, key)?
                .ok_or_else(|| spill_error(std::io::Error::other("a tile lists a block the index lacks")))?;
            out.push((layer, key, bytes));
        }
        for (layer, key, _) in &out {
            self.index[*layer].remove(key);
        }
        for tile in tiles {
            let Some(list) = self.tiles.get_mut(&tile) else { continue };
            list.retain(|&(_, key)| !within(geometry, key, center, self.radius));
            if list.is_empty() {
                self.tiles.remove(&tile);
            }
        }
        Ok(out)
    }
}

/// Whether block `key`'s centre lies within `radius` of `center`.
pub(crate) fn within(geometry: &Geometry, key: BlockKey, center: [f64; 3], radius: f64) -> bool {
    let c = geometry.block_center(key.coord());
    (0..3).map(|a| (c[a] - center[a]).powi(2)).sum::<f64>() <= radius * radius
}

fn spill_error(e: std::io::Error) -> MapError {
    MapError::File { path: "<spill file of memory_radius>".into(), reason: e.to_string() }
}
