//! The native `.mlmap` file: lossless, versioned, checksummed, written atomically.
//!
//! Layout (little endian): the 8-byte magic `MLMAP\0\r\n`, a `u32` format
//! version, a `u64` header length and a JSON header (map parameters, scan
//! count, and per layer its name, kind, channels, parameters, class names and
//! block count); then per layer, blocks in ascending key order, each a `u64`
//! LA3DM block key followed by its statistics (`f32`, sparse: a bitmap of
//! non-zero cells, per cell a bitmap of non-zero channels and their values);
//! then a CRC-32 of everything before it.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{MapError, Result};
use crate::geometry::BlockKey;
use crate::grid::{BlockStats, CellStats, LayerGrid};
use crate::layer::Layer;
use crate::map::{Map, MapParams, MAX_CHANNELS};

/// The most memory a loaded layer's plane tables may take (blocks × channels × 4 bytes).
const MAX_TABLE_BYTES: usize = 1 << 33;

const MAGIC: &[u8; 8] = b"MLMAP\0\r\n";
/// Current format version.
pub const VERSION: u32 = 1;

/// The JSON header of a map file.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FileHeader {
    pub params: MapParams,
    pub scans: u64,
    pub layers: Vec<LayerHeader>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LayerHeader {
    pub name: String,
    pub kind: String,
    pub channels: usize,
    pub params: serde_json::Value,
    pub class_names: Vec<String>,
    pub blocks: usize,
}

fn file_err(path: &Path, reason: impl Into<String>) -> MapError {
    MapError::File { path: path.display().to_string(), reason: reason.into() }
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> MapError + '_ {
    move |source| MapError::Io { path: path.display().to_string(), source }
}

/// Bit `i` of a little-endian bitmap.
fn bit(mask: &[u8], i: usize) -> bool {
    mask[i / 8] & (1 << (i % 8)) != 0
}

/// A block as: a bitmap of cells with any non-zero statistic; per such cell a
/// bitmap of its non-zero channels and those values. Zero means all bits
/// zero, so the encoding is lossless; most cells and channels are zero.
fn write_block(out: &mut Vec<u8>, block: BlockStats, channels: usize) {
    let cells: Vec<CellStats> = block.cells().collect();
    let mut cell_mask = vec![0u8; cells.len().div_ceil(8)];
    for (i, c) in cells.iter().enumerate() {
        if c.iter().any(|v| v.to_bits() != 0) {
            cell_mask[i / 8] |= 1 << (i % 8);
        }
    }
    out.extend_from_slice(&cell_mask);
    for (i, c) in cells.iter().enumerate() {
        if !bit(&cell_mask, i) {
            continue;
        }
        let mut m = vec![0u8; channels.div_ceil(8)];
        for (j, v) in c.iter().enumerate() {
            if v.to_bits() != 0 {
                m[j / 8] |= 1 << (j % 8);
            }
        }
        out.extend_from_slice(&m);
        for v in c.iter().filter(|v| v.to_bits() != 0) {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
}

fn read_block(r: &mut Reader, grid: &mut LayerGrid, slot: u32, layer: &str) -> Result<()> {
    let (cells, channels) = (grid.cells_per_block(), grid.channels());
    let what = format!("block of layer `{layer}`");
    let cell_mask = r.take(cells.div_ceil(8), &what)?.to_vec();
    for i in 0..cells {
        if !bit(&cell_mask, i) {
            continue;
        }
        let m = r.take(channels.div_ceil(8), &what)?.to_vec();
        for j in 0..channels {
            if bit(&m, j) {
                let v = r.take(4, &what)?;
                grid.plane_mut(slot, j)[i] = f32::from_le_bytes(v.try_into().expect("4 bytes"));
            }
        }
    }
    Ok(())
}

/// Serialises a map to bytes.
pub fn to_bytes(map: &Map) -> Vec<u8> {
    let (params, layers, grids, scans) = map.parts();
    let header = FileHeader {
        params: *params,
        scans,
        layers: layers
            .iter()
            .zip(grids)
            .map(|(l, g)| LayerHeader {
                name: l.name().to_string(),
                kind: l.kind().to_string(),
                channels: l.channels(),
                params: l.params(),
                class_names: l.class_names(),
                blocks: g.len(),
            })
            .collect(),
    };
    let json = serde_json::to_vec(&header).expect("header serialises");
    // Keys and cell masks are always written; the values grow as they come, so
    // saving needs about the file's size, not the map's planes (mostly zeros).
    let stats: usize = grids.iter().map(|g| g.len() * (8 + g.cells_per_block().div_ceil(8))).sum();
    let mut out = Vec::with_capacity(8 + 4 + 8 + json.len() + stats + 4);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(json.len() as u64).to_le_bytes());
    out.extend_from_slice(&json);
    for g in grids {
        for key in g.sorted_keys() {
            out.extend_from_slice(&key.0.to_le_bytes());
            write_block(&mut out, g.block(key).expect("listed key"), g.channels());
        }
    }
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// Writes a map atomically: a temporary file in the same folder, fsync, rename.
pub fn save(map: &Map, path: &Path) -> Result<()> {
    let bytes = to_bytes(map);
    crate::atomic::write_bytes_atomic(path, &bytes).map_err(io_err(path))
}

struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
    path: &'a Path,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        if self.bytes.len() - self.pos < n {
            return Err(file_err(self.path, format!("truncated while reading {what}")));
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
}

/// Header and grids of a map file, checked but not yet bound to layers.
pub struct MapFile {
    pub header: FileHeader,
    pub grids: Vec<LayerGrid>,
}

/// Parses and verifies map-file bytes.
pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<MapFile> {
    if bytes.len() < MAGIC.len() + 4 + 8 + 4 {
        return Err(file_err(path, format!("too short ({} bytes) to be a map file", bytes.len())));
    }
    if &bytes[..8] != MAGIC {
        return Err(file_err(path, "not an mlmap file (bad magic)"));
    }
    let body = &bytes[..bytes.len() - 4];
    let stored = u32::from_le_bytes(bytes[bytes.len() - 4..].try_into().expect("4 bytes"));
    let mut r = Reader { bytes: body, pos: 8, path };
    let version = u32::from_le_bytes(r.take(4, "version")?.try_into().expect("4 bytes"));
    if version != VERSION {
        return Err(file_err(path, format!("format version {version}; this mlmap reads version {VERSION}")));
    }
    let header_len = u64::from_le_bytes(r.take(8, "header length")?.try_into().expect("8 bytes")) as usize;
    if header_len > body.len() {
        return Err(file_err(path, "truncated or corrupt: header length exceeds the file"));
    }
    if crc32fast::hash(body) != stored {
        return Err(file_err(path, "checksum mismatch: the file is truncated or corrupted"));
    }
    let header: FileHeader = serde_json::from_slice(r.take(header_len, "header")?)
        .map_err(|e| file_err(path, format!("bad header: {e}")))?;
    // Sizes are checked before anything is allocated: a valid checksum does not make a header honest.
    header.params.validate().map_err(|e| file_err(path, format!("bad header: {e}")))?;
    let cells = header.params.geometry.cells_per_block();
    let min_block = 8 + cells.div_ceil(8);
    let blocks: usize = header.layers.iter().map(|l| l.blocks).fold(0, usize::saturating_add);
    if blocks > (body.len() - r.pos) / min_block {
        return Err(file_err(path, format!("the header says {blocks} blocks, more than the file can hold")));
    }
    for l in &header.layers {
        if !(1..=MAX_CHANNELS).contains(&l.channels) {
            return Err(file_err(
                path,
                format!("layer `{}` has {} channels (1 to {MAX_CHANNELS})", l.name, l.channels),
            ));
        }
        // Each block keeps a plane index per channel, stored or not.
        let table = l.blocks.saturating_mul(l.channels).saturating_mul(4);
        if table > MAX_TABLE_BYTES {
            return Err(file_err(
                path,
                format!(
                    "layer `{}`: {} blocks × {} channels would need {} GiB of plane tables",
                    l.name,
                    l.blocks,
                    l.channels,
                    table >> 30
                ),
            ));
        }
    }
    let mut grids = Vec::with_capacity(header.layers.len());
    for l in &header.layers {
        let mut g = LayerGrid::new(l.channels, cells);
        for _ in 0..l.blocks {
            let key = BlockKey(u64::from_le_bytes(r.take(8, "block key")?.try_into().expect("8 bytes")));
            if g.contains(key) {
                return Err(file_err(path, format!("layer `{}`: block {:?} is stored twice", l.name, key.coord())));
            }
            let slot = g.slot_or_insert(key);
            read_block(&mut r, &mut g, slot, &l.name)?;
        }
        grids.push(g);
    }
    if r.pos != body.len() {
        return Err(file_err(path, format!("{} unexpected trailing bytes", body.len() - r.pos)));
    }
    Ok(MapFile { header, grids })
}

/// Loads a map file; `make_layer(kind, name, params)` rebuilds each layer.
pub fn load<F>(path: &Path, make_layer: F) -> Result<Map>
where
    F: Fn(&LayerHeader) -> Result<Box<dyn Layer>>,
{
    let bytes = std::fs::read(path).map_err(io_err(path))?;
    let file = from_bytes(&bytes, path)?;
    let layers = file.header.layers.iter().map(&make_layer).collect::<Result<Vec<_>>>()?;
    for (l, h) in layers.iter().zip(&file.header.layers) {
        if l.channels() != h.channels {
            return Err(file_err(
                path,
                format!(
                    "layer `{}` has {} channels in the file, the plugin expects {}",
                    h.name,
                    h.channels,
                    l.channels()
                ),
            ));
        }
    }
    Map::from_parts(file.header.params, layers, file.grids, file.header.scans)
}
