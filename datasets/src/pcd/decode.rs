//! The point data after a PCD header, decoded into one column of numbers per
//! field element, whatever the encoding (ascii, binary, binary_compressed).

use std::path::Path;

use super::header::{PcdEncoding, PcdField, PcdHeader, ScalarKind};
use crate::error::{parse_number, DatasetError};

/// Decoded values: `columns[k][p]` is element `k` (fields flattened in header
/// order, `COUNT` elements each) of point `p`. Integers are exact in `f64`;
/// packed colours hold their 32 bits as an integer.
pub(crate) type Columns = Vec<Vec<f64>>;

/// Decodes the data section of `file` (the whole file's bytes) described by `header`.
pub(crate) fn decode_points(path: &Path, header: &PcdHeader, file: &[u8]) -> Result<Columns, DatasetError> {
    let data = file.get(header.data_offset..).unwrap_or_default();
    match header.encoding {
        PcdEncoding::Ascii => decode_ascii(path, header, data),
        PcdEncoding::Binary => {
            let needed = binary_len(path, header)?;
            if data.len() < needed {
                return Err(truncated(
                    path,
                    "binary point data",
                    header.data_offset.saturating_add(needed),
                    file.len(),
                ));
            }
            // Bytes past the points are ignored: PCL pads binary files to whole pages.
            Ok(decode_records(header, &data[..needed]))
        }
        PcdEncoding::BinaryCompressed => decode_compressed(path, header, file),
    }
}

fn binary_len(path: &Path, header: &PcdHeader) -> Result<usize, DatasetError> {
    header
        .points
        .checked_mul(header.point_size())
        .ok_or_else(|| DatasetError::invalid(path, "POINTS x point size overflows"))
}

fn truncated(path: &Path, what: &'static str, expected: usize, actual: usize) -> DatasetError {
    DatasetError::Truncated { path: path.to_path_buf(), what, expected: expected as u64, actual: actual as u64 }
}

/// Element `k` of the flattened layout: which field it belongs to.
fn element_fields(header: &PcdHeader) -> Vec<&PcdField> {
    header.fields.iter().flat_map(|f| std::iter::repeat_n(f, f.count)).collect()
}

fn decode_ascii(path: &Path, header: &PcdHeader, data: &[u8]) -> Result<Columns, DatasetError> {
    let elements = element_fields(header);
    let width = elements.len();
    // Never trust POINTS for an allocation: a row of `width` values takes at least `2 * width` bytes.
    let capacity = header.points.min(data.len() / (2 * width.max(1)) + 1);
    let mut columns: Columns = vec![Vec::with_capacity(capacity); width];
    let mut tokens: Vec<&str> = Vec::with_capacity(width);
    let mut rows = 0;
    for (index, raw_line) in data.split(|&b| b == b'\n').enumerate() {
        if rows == header.points {
            break; // like PCL, rows past POINTS are not read
        }
        let line_no = header.header_lines + index + 1;
        let line = std::str::from_utf8(raw_line)
            .map_err(|_| DatasetError::syntax(path, line_no, "ASCII point row is not text"))?;
        tokens.clear();
        // Extra trailing tokens are ignored: the LA3DM annotated scans carry an
        // undeclared fifth column.
        tokens.extend(line.split_whitespace().take(width));
        if tokens.is_empty() {
            continue;
        }
        if tokens.len() < width {
            return Err(DatasetError::TokenCount {
                path: path.to_path_buf(),
                line: line_no,
                expected: width,
                found: tokens.len(),
            });
        }
        for ((column, field), token) in columns.iter_mut().zip(&elements).zip(&tokens) {
            let value = if field.is_packed_colour() {
                parse_packed_colour(path, line_no, token)?
            } else {
                parse_number(path, line_no, token)?
            };
            column.push(value);
        }
        rows += 1;
    }
    if rows < header.points {
        return Err(DatasetError::MissingRows { path: path.to_path_buf(), expected: header.points, found: rows });
    }
    Ok(columns)
}

/// PCL writes `rgb` in ASCII as the unsigned integer of its bits; older
/// writers printed the float, whose bits are the colour.
fn parse_packed_colour(path: &Path, line: usize, token: &str) -> Result<f64, DatasetError> {
    if let Ok(bits) = token.parse::<u32>() {
        return Ok(bits as f64);
    }
    let value = parse_number(path, line, token)? as f32;
    Ok(value.to_bits() as f64)
}

/// Row-major records: point after point, fields in header order.
fn decode_records(header: &PcdHeader, data: &[u8]) -> Columns {
    let elements = element_fields(header);
    let point_size = header.point_size();
    let mut columns: Columns = vec![Vec::with_capacity(header.points); elements.len()];
    if point_size == 0 {
        return columns;
    }
    for record in data.chunks_exact(point_size) {
        let mut offset = 0;
        for (column, field) in columns.iter_mut().zip(&elements) {
            column.push(read_value(field, &record[offset..offset + field.size]));
            offset += field.size;
        }
    }
    columns
}

/// `u32` compressed size, `u32` uncompressed size, LZF data; after
/// decompression each field is one contiguous column over all points.
fn decode_compressed(path: &Path, header: &PcdHeader, file: &[u8]) -> Result<Columns, DatasetError> {
    let data = file.get(header.data_offset..).unwrap_or_default();
    let (Some(compressed_word), Some(uncompressed_word)) = (data.get(0..4), data.get(4..8)) else {
        return Err(truncated(path, "binary_compressed size words", header.data_offset + 8, file.len()));
    };
    let compressed_len = u32_le(compressed_word) as usize;
    let uncompressed_len = u32_le(uncompressed_word) as usize;
    let needed = binary_len(path, header)?;
    if uncompressed_len != needed {
        return Err(DatasetError::Decompression {
            path: path.to_path_buf(),
            message: format!(
                "uncompressed size is {uncompressed_len} bytes, the header needs {needed} ({} points of {} bytes)",
                header.points,
                header.point_size()
            ),
        });
    }
    let Some(compressed) = data.get(8..8 + compressed_len) else {
        return Err(truncated(path, "compressed point data", header.data_offset + 8 + compressed_len, file.len()));
    };
    // An LZF token expands at most 88-fold (3 bytes → 264); refusing more keeps a
    // corrupt size word from allocating gigabytes.
    if needed > compressed_len.saturating_mul(LZF_MAX_EXPANSION) {
        return Err(DatasetError::Decompression {
            path: path.to_path_buf(),
            message: format!("{compressed_len} compressed bytes cannot hold {needed} bytes of points"),
        });
    }
    let raw = if needed == 0 {
        Vec::new()
    } else {
        lzf_rust::decompress_into_vec(compressed, needed)
            .map_err(|e| DatasetError::Decompression { path: path.to_path_buf(), message: e.to_string() })?
    };

    let mut columns: Columns = Vec::with_capacity(header.values_per_point());
    let mut block_start = 0;
    for field in &header.fields {
        let block = &raw[block_start..block_start + header.points * field.byte_len()];
        for element in 0..field.count {
            let column = block
                .chunks_exact(field.byte_len())
                .map(|point| read_value(field, &point[element * field.size..(element + 1) * field.size]))
                .collect();
            columns.push(column);
        }
        block_start += block.len();
    }
    Ok(columns)
}

/// The largest ratio of output to input of any LZF token (a 3-byte back-reference copying 264 bytes).
const LZF_MAX_EXPANSION: usize = 88;

fn u32_le(bytes: &[u8]) -> u32 {
    u32::from_le_bytes(array(bytes))
}

/// The first `N` bytes as an array; callers slice exactly `N` bytes.
fn array<const N: usize>(bytes: &[u8]) -> [u8; N] {
    let mut out = [0; N];
    out.copy_from_slice(&bytes[..N]);
    out
}

/// One little-endian element of `field` (`bytes.len() == field.size`).
fn read_value(field: &PcdField, bytes: &[u8]) -> f64 {
    if field.is_packed_colour() {
        return u32_le(bytes) as f64;
    }
    match (field.kind, field.size) {
        (ScalarKind::Float, 4) => f32::from_le_bytes(array(bytes)) as f64,
        (ScalarKind::Float, _) => f64::from_le_bytes(array(bytes)),
        (ScalarKind::Unsigned, 1) => bytes[0] as f64,
        (ScalarKind::Unsigned, 2) => u16::from_le_bytes(array(bytes)) as f64,
        (ScalarKind::Unsigned, 4) => u32_le(bytes) as f64,
        (ScalarKind::Unsigned, _) => u64::from_le_bytes(array(bytes)) as f64,
        (ScalarKind::Signed, 1) => bytes[0] as i8 as f64,
        (ScalarKind::Signed, 2) => i16::from_le_bytes(array(bytes)) as f64,
        (ScalarKind::Signed, 4) => i32::from_le_bytes(array(bytes)) as f64,
        (ScalarKind::Signed, _) => i64::from_le_bytes(array(bytes)) as f64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(name: &str, kind: ScalarKind, size: usize) -> PcdField {
        PcdField { name: name.into(), kind, size, count: 1 }
    }

    #[test]
    fn every_number_type_is_read_little_endian() {
        assert_eq!(read_value(&field("a", ScalarKind::Float, 4), &1.5f32.to_le_bytes()), 1.5);
        assert_eq!(read_value(&field("a", ScalarKind::Float, 8), &(-2.25f64).to_le_bytes()), -2.25);
        assert_eq!(read_value(&field("a", ScalarKind::Unsigned, 1), &[200]), 200.0);
        assert_eq!(read_value(&field("a", ScalarKind::Unsigned, 2), &60000u16.to_le_bytes()), 60000.0);
        assert_eq!(read_value(&field("a", ScalarKind::Unsigned, 4), &4_000_000_000u32.to_le_bytes()), 4e9);
        assert_eq!(read_value(&field("a", ScalarKind::Unsigned, 8), &7u64.to_le_bytes()), 7.0);
        assert_eq!(read_value(&field("a", ScalarKind::Signed, 1), &[0xFF]), -1.0);
        assert_eq!(read_value(&field("a", ScalarKind::Signed, 2), &(-300i16).to_le_bytes()), -300.0);
        assert_eq!(read_value(&field("a", ScalarKind::Signed, 4), &(-70000i32).to_le_bytes()), -70000.0);
        assert_eq!(read_value(&field("a", ScalarKind::Signed, 8), &(-5i64).to_le_bytes()), -5.0);
    }

    #[test]
    fn packed_colour_keeps_its_bits_even_when_they_spell_nan() {
        let rgb = field("rgb", ScalarKind::Float, 4);
        let bits: u32 = 0xFFFF_8040;
        assert_eq!(read_value(&rgb, &bits.to_le_bytes()), bits as f64);
        let p = Path::new("c.pcd");
        assert_eq!(parse_packed_colour(p, 1, "4294934592").ok(), Some(bits as f64));
        let as_float = f32::from_bits(0x00FF_8040);
        assert_eq!(parse_packed_colour(p, 1, &format!("{as_float:e}")).ok(), Some(0x00FF_8040 as f64));
    }
}
