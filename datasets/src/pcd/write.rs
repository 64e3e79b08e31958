//! Writing a [`Scan`] as a PCD v0.7 file that PCL and our reader both load.

use std::borrow::Cow;
use std::path::Path;

use mlmap_core::Scan;

use super::header::{PcdEncoding, ScalarKind};
use crate::error::DatasetError;

/// Writes `scan` to `path`: points in the map frame (`x y z`, F4), then `label`
/// (U4), `traversability` (F4) and every named field (F4) when present, and
/// `VIEWPOINT` = the scan origin with identity orientation, so that
/// [`read_pcd`](super::read_pcd) gives back the same scan.
pub fn write_pcd(path: impl AsRef<Path>, scan: &Scan, encoding: PcdEncoding) -> Result<(), DatasetError> {
    let path = path.as_ref();
    let bytes =
        encode_pcd(scan, encoding).map_err(|reason| DatasetError::Unwritable { path: path.to_path_buf(), reason })?;
    mlmap_core::atomic::write_bytes_atomic(path, &bytes).map_err(|e| DatasetError::io(path, e))
}

/// The names the reader gives a meaning of their own; a named field may not use them.
const RESERVED_NAMES: [&str; 5] = ["x", "y", "z", "label", "_"];

enum Values<'a> {
    Float(Cow<'a, [f32]>),
    Unsigned(&'a [u32]),
}

struct Column<'a> {
    name: &'a str,
    values: Values<'a>,
}

impl Column<'_> {
    fn kind(&self) -> ScalarKind {
        match self.values {
            Values::Float(_) => ScalarKind::Float,
            Values::Unsigned(_) => ScalarKind::Unsigned,
        }
    }

    fn len(&self) -> usize {
        match &self.values {
            Values::Float(v) => v.len(),
            Values::Unsigned(v) => v.len(),
        }
    }

    fn push_bytes(&self, point: usize, out: &mut Vec<u8>) {
        match &self.values {
            Values::Float(v) => out.extend_from_slice(&v[point].to_le_bytes()),
            Values::Unsigned(v) => out.extend_from_slice(&v[point].to_le_bytes()),
        }
    }

    fn push_text(&self, point: usize, out: &mut String) {
        match &self.values {
            // PCL prints and parses `nan`; Rust's `{}` of an f32 is the shortest exact form.
            Values::Float(v) if v[point].is_nan() => out.push_str("nan"),
            Values::Float(v) => out.push_str(&v[point].to_string()),
            Values::Unsigned(v) => out.push_str(&v[point].to_string()),
        }
    }
}

fn columns(scan: &Scan) -> Result<Vec<Column<'_>>, String> {
    let points = scan.map_points();
    let axis = |i: usize| points.iter().map(|p| p[i]).collect::<Vec<f32>>();
    let mut columns = vec![
        Column { name: "x", values: Values::Float(Cow::Owned(axis(0))) },
        Column { name: "y", values: Values::Float(Cow::Owned(axis(1))) },
        Column { name: "z", values: Values::Float(Cow::Owned(axis(2))) },
    ];
    if let Some(labels) = &scan.labels {
        columns.push(Column { name: "label", values: Values::Unsigned(labels) });
    }
    for (name, values) in &scan.fields {
        let printable = !name.is_empty() && !name.chars().any(|c| c.is_whitespace() || c.is_control());
        if !printable || RESERVED_NAMES.contains(&name.as_str()) {
            return Err(format!("field name `{name}` cannot be a PCD field"));
        }
        columns.push(Column { name, values: Values::Float(Cow::Borrowed(values)) });
    }
    for column in &columns {
        if column.len() != points.len() {
            return Err(format!("channel `{}` has {} values for {} points", column.name, column.len(), points.len()));
        }
    }
    Ok(columns)
}

/// The whole file as bytes.
pub(crate) fn encode_pcd(scan: &Scan, encoding: PcdEncoding) -> Result<Vec<u8>, String> {
    let columns = columns(scan)?;
    let n = scan.len();
    let list = |f: &dyn Fn(&Column) -> String| columns.iter().map(f).collect::<Vec<_>>().join(" ");
    let [ox, oy, oz] = scan.origin;
    let mut out = format!(
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {}\nSIZE {}\nTYPE {}\nCOUNT {}\n\
         WIDTH {n}\nHEIGHT 1\nVIEWPOINT {ox} {oy} {oz} 1 0 0 0\nPOINTS {n}\nDATA {}\n",
        list(&|c| c.name.to_string()),
        list(&|_| "4".to_string()),
        list(&|c| c.kind().letter().to_string()),
        list(&|_| "1".to_string()),
        encoding.keyword(),
    )
    .into_bytes();
    match encoding {
        PcdEncoding::Ascii => {
            let mut text = String::new();
            for point in 0..n {
                for (i, column) in columns.iter().enumerate() {
                    if i > 0 {
                        text.push(' ');
                    }
                    column.push_text(point, &mut text);
                }
                text.push('\n');
            }
            out.extend_from_slice(text.as_bytes());
        }
        PcdEncoding::Binary => {
            for point in 0..n {
                for column in &columns {
                    column.push_bytes(point, &mut out);
                }
            }
        }
        PcdEncoding::BinaryCompressed => {
            let mut raw = Vec::with_capacity(n * 4 * columns.len());
            for column in &columns {
                for point in 0..n {
                    column.push_bytes(point, &mut raw);
                }
            }
            let mut compressed = vec![0; lzf_rust::max_compressed_size(raw.len())];
            let compressed_len = if raw.is_empty() {
                0
            } else {
                lzf_rust::compress(&raw, &mut compressed).map_err(|e| format!("LZF compression failed: {e}"))?
            };
            let too_large = |_| format!("{} bytes of point data do not fit binary_compressed", raw.len());
            out.extend_from_slice(&u32::try_from(compressed_len).map_err(too_large)?.to_le_bytes());
            out.extend_from_slice(&u32::try_from(raw.len()).map_err(too_large)?.to_le_bytes());
            out.extend_from_slice(&compressed[..compressed_len]);
        }
    }
    Ok(out)
}
