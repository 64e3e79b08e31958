//! The native `.mlmap` file: lossless, versioned, checksummed, written atomically.
//!
//! Layout (little endian): the 8-byte magic `MLMAP\0\r\n`, a `u32` format
//! version, a `u64` header length and a JSON header (map parameters, scan
//! count, and per layer its name, kind, channels, parameters, class names and
//! block count); then per layer, blocks in ascending key order, each a `u64`
//! LA3DM block key followed by its statistics (`f32`, sparse: a bitmap of
//! non-zero cells, per cell a bitmap of non-zero channels and their values);
//! then a CRC-32 of everything before it.

use std::io::{Read, Write};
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
    let mut m = vec![0u8; channels.div_ceil(8)];
    for (i, c) in cells.iter().enumerate() {
        if !bit(&cell_mask, i) {
            continue;
        }
        m.fill(0);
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

/// `what` names the block's layer in errors.
fn read_block(r: &mut Reader, grid: &mut LayerGrid, slot: u32, what: &str) -> Result<()> {
    let (cells, channels) = (grid.cells_per_block(), grid.channels());
    let cell_mask = r.take(cells.div_ceil(8), what)?.to_vec();
    let mut m = vec![0u8; channels.div_ceil(8)];
    for i in 0..cells {
        if !bit(&cell_mask, i) {
            continue;
        }
        let mask_len = m.len();
        m.copy_from_slice(r.take(mask_len, what)?);
        let n = m.iter().map(|b| b.count_ones() as usize).sum::<usize>();
        let values = r.take(4 * n, what)?;
        let mut values = values.chunks_exact(4);
        for j in (0..channels).filter(|&j| bit(&m, j)) {
            let v = values.next().expect("one value per set bit");
            grid.plane_mut(slot, j)[i] = f32::from_le_bytes(v.try_into().expect("4 bytes"));
        }
    }
    Ok(())
}

/// Passes bytes on and keeps their CRC-32.
struct Hashing<W> {
    inner: W,
    crc: crc32fast::Hasher,
}

impl<W: Write> Write for Hashing<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.crc.update(&buf[..n]);
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// Writes a map file to `out` block by block: saving holds one block's
/// encoding at a time, never a copy of the file.
/// A map in bounded memory writes its spilled blocks too, in key order among
/// the others: the same bytes as with every block in RAM.
pub fn write_to(map: &Map, out: &mut dyn Write) -> std::io::Result<()> {
    let (params, layers, grids, scans) = map.parts();
    let spill = map.spill();
    let header = FileHeader {
        params: *params,
        scans,
        layers: layers
            .iter()
            .zip(grids)
            .enumerate()
            .map(|(i, (l, g))| LayerHeader {
                name: l.name().to_string(),
                kind: l.kind().to_string(),
                channels: l.channels(),
                params: l.params(),
                class_names: l.class_names(),
                blocks: g.len() + spill.map_or(0, |s| s.len(i)),
            })
            .collect(),
    };
    let json = serde_json::to_vec(&header).expect("header serialises");
    let mut w = Hashing { inner: out, crc: crc32fast::Hasher::new() };
    w.write_all(MAGIC)?;
    w.write_all(&VERSION.to_le_bytes())?;
    w.write_all(&(json.len() as u64).to_le_bytes())?;
    w.write_all(&json)?;
    let mut block = Vec::new();
    for (i, g) in grids.iter().enumerate() {
        let mut keys = g.sorted_keys();
        if let Some(s) = spill {
            keys.extend(s.keys(i));
            keys.sort_unstable();
        }
        for key in keys {
            block.clear();
            block.extend_from_slice(&key.0.to_le_bytes());
            match (g.block(key), spill) {
                (Some(b), _) => write_block(&mut block, b, g.channels()),
                (None, Some(s)) => {
                    let bytes = s.read(i, key).map_err(|e| std::io::Error::other(e.to_string()))?;
                    block.extend_from_slice(&bytes.expect("a spilled key"));
                }
                (None, None) => unreachable!("keys come from the grid or the spill"),
            }
            w.write_all(&block)?;
        }
    }
    let crc = w.crc.finalize();
    w.inner.write_all(&crc.to_le_bytes())
}

/// One block of `grid` in the file's block encoding (without its key).
pub fn encode_block(grid: &LayerGrid, key: BlockKey) -> Vec<u8> {
    let mut out = Vec::new();
    write_block(&mut out, grid.block(key).expect("a block of the grid"), grid.channels());
    out
}

/// Puts a block encoded by [`encode_block`] into `grid` (which must lack it).
pub fn decode_block(grid: &mut LayerGrid, key: BlockKey, bytes: &[u8]) -> Result<()> {
    let path = Path::new("<spill file of memory_radius>");
    let mut src = bytes;
    let mut r = Reader { src: &mut src, pos: 0, len: bytes.len(), path, buf: Vec::new() };
    let slot = grid.slot_or_insert(key);
    read_block(&mut r, grid, slot, "spilled block")
}

/// Serialises a map to bytes (an error only where a bounded map's spill file cannot be read).
pub fn to_bytes(map: &Map) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    write_to(map, &mut out).map_err(io_err(Path::new("<map in memory>")))?;
    Ok(out)
}

/// Writes a map atomically: a temporary file in the same folder, fsync, rename.
pub fn save(map: &Map, path: &Path) -> Result<()> {
    crate::atomic::write_atomic(path, |w| write_to(map, w)).map_err(io_err(path))
}

/// Reads the parts of a map file in order, from memory or a file.
struct Reader<'a> {
    src: &'a mut dyn Read,
    /// Bytes read so far, and the length of what is read (the file without its CRC).
    pos: usize,
    len: usize,
    path: &'a Path,
    buf: Vec<u8>,
}

impl Reader<'_> {
    fn take(&mut self, n: usize, what: &str) -> Result<&[u8]> {
        if self.len - self.pos < n {
            return Err(file_err(self.path, format!("truncated while reading {what}")));
        }
        self.buf.resize(n, 0);
        self.src.read_exact(&mut self.buf).map_err(io_err(self.path))?;
        self.pos += n;
        Ok(&self.buf)
    }

    fn u32(&mut self, what: &str) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take(4, what)?.try_into().expect("4 bytes")))
    }

    fn u64(&mut self, what: &str) -> Result<u64> {
        Ok(u64::from_le_bytes(self.take(8, what)?.try_into().expect("8 bytes")))
    }
}

/// Header and grids of a map file, checked but not yet bound to layers.
pub struct MapFile {
    pub header: FileHeader,
    pub grids: Vec<LayerGrid>,
}

/// The smallest map file: magic, version, header length, CRC.
const MIN_LEN: usize = MAGIC.len() + 4 + 8 + 4;

/// Parses and verifies map-file bytes.
pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<MapFile> {
    if bytes.len() < MIN_LEN {
        return Err(file_err(path, format!("too short ({} bytes) to be a map file", bytes.len())));
    }
    let body = &bytes[..bytes.len() - 4];
    let stored = u32::from_le_bytes(bytes[bytes.len() - 4..].try_into().expect("4 bytes"));
    parse(&mut &body[..], body.len(), stored, crc32fast::hash(body), path)
}

/// Reads and verifies a map file in two passes, its checksum then its
/// content, so that loading holds the map and a buffer, never the whole file.
pub fn from_file(path: &Path) -> Result<MapFile> {
    use std::io::{Seek, SeekFrom};
    let mut file = std::fs::File::open(path).map_err(io_err(path))?;
    let len = file.metadata().map_err(io_err(path))?.len() as usize;
    if len < MIN_LEN {
        return Err(file_err(path, format!("too short ({len} bytes) to be a map file")));
    }
    let body = len - 4;
    let mut crc = crc32fast::Hasher::new();
    let mut reader = std::io::BufReader::with_capacity(1 << 20, &mut file);
    let mut left = body;
    while left > 0 {
        let chunk = std::io::BufRead::fill_buf(&mut reader).map_err(io_err(path))?;
        if chunk.is_empty() {
            return Err(file_err(path, "the file shrank while it was read"));
        }
        let n = chunk.len().min(left);
        crc.update(&chunk[..n]);
        std::io::BufRead::consume(&mut reader, n);
        left -= n;
    }
    let mut stored = [0u8; 4];
    reader.read_exact(&mut stored).map_err(io_err(path))?;
    drop(reader);
    file.seek(SeekFrom::Start(0)).map_err(io_err(path))?;
    let mut src = std::io::BufReader::with_capacity(1 << 20, file).take(body as u64);
    parse(&mut src, body, u32::from_le_bytes(stored), crc.finalize(), path)
}

/// Parses a map file's `len` bytes before its CRC from `src`; `stored` and
/// `computed` are the file's CRC and that of those bytes.
fn parse(src: &mut dyn Read, len: usize, stored: u32, computed: u32, path: &Path) -> Result<MapFile> {
    let mut r = Reader { src, pos: 0, len, path, buf: Vec::new() };
    if r.take(8, "magic")? != MAGIC {
        return Err(file_err(path, "not an mlmap file (bad magic)"));
    }
    let version = r.u32("version")?;
    if version != VERSION {
        return Err(file_err(path, format!("format version {version}; this mlmap reads version {VERSION}")));
    }
    let header_len = r.u64("header length")? as usize;
    if header_len > len {
        return Err(file_err(path, "truncated or corrupt: header length exceeds the file"));
    }
    if computed != stored {
        return Err(file_err(path, "checksum mismatch: the file is truncated or corrupted"));
    }
    let header: FileHeader = serde_json::from_slice(r.take(header_len, "header")?)
        .map_err(|e| file_err(path, format!("bad header: {e}")))?;
    // Sizes are checked before anything is allocated: a valid checksum does not make a header honest.
    header.params.validate().map_err(|e| file_err(path, format!("bad header: {e}")))?;
    let cells = header.params.geometry.cells_per_block();
    let min_block = 8 + cells.div_ceil(8);
    let blocks: usize = header.layers.iter().map(|l| l.blocks).fold(0, usize::saturating_add);
    if blocks > (len - r.pos) / min_block {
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
        let what = format!("block of layer `{}`", l.name);
        for _ in 0..l.blocks {
            let key = BlockKey(r.u64("block key")?);
            if g.contains(key) {
                return Err(file_err(path, format!("layer `{}`: block {:?} is stored twice", l.name, key.coord())));
            }
            let slot = g.slot_or_insert(key);
            read_block(&mut r, &mut g, slot, &what)?;
        }
        grids.push(g);
    }
    if r.pos != len {
        return Err(file_err(path, format!("{} unexpected trailing bytes", len - r.pos)));
    }
    Ok(MapFile { header, grids })
}

/// Loads a map file; `make_layer(kind, name, params)` rebuilds each layer.
pub fn load<F>(path: &Path, make_layer: F) -> Result<Map>
where
    F: Fn(&LayerHeader) -> Result<Box<dyn Layer>>,
{
    let file = from_file(path)?;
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
