//! Our own PCD (Point Cloud Data, v0.5/v0.7) reader and writer.
//!
//! Written here rather than taken from `pcd-rs` because the shared LA3DM
//! annotated scans have an undeclared extra column, which that crate rejects
//! (ASCII rows may carry more tokens than declared; the extra ones are ignored).
//!
//! Points in a PCD file are taken to be in the map frame, the sensor origin is
//! the `VIEWPOINT` translation (its orientation is not used), a `label` field
//! becomes [`Scan::labels`], and every other field (`traversability` among them) goes into [`Scan::fields`] by name (an element of a
//! multi-element field as `name_<j>`, PCL's packed `rgb`/`rgba` as `r`, `g`,
//! `b`(, `a`) in 0..=255, padding `_` not at all). NaN points are kept.

mod decode;
mod header;
mod write;

use std::collections::BTreeMap;
use std::path::Path;

use mlmap_core::Scan;

pub use header::{PcdEncoding, PcdField, PcdHeader, ScalarKind};
pub use write::write_pcd;

use crate::error::{read_bytes, DatasetError};
use decode::{decode_points, Columns};

/// Reads a PCD file into a scan in the map frame.
pub fn read_pcd(path: impl AsRef<Path>) -> Result<Scan, DatasetError> {
    let path = path.as_ref();
    parse_pcd(path, &read_bytes(path)?)
}

/// Parses the bytes of a whole PCD file; `path` names it in errors.
pub fn parse_pcd(path: &Path, bytes: &[u8]) -> Result<Scan, DatasetError> {
    let header = PcdHeader::parse(path, bytes)?;
    let columns = decode_points(path, &header, bytes)?;
    scan_from_columns(path, &header, columns)
}

/// Reads only the header of a PCD file.
pub fn read_pcd_header(path: impl AsRef<Path>) -> Result<PcdHeader, DatasetError> {
    let path = path.as_ref();
    PcdHeader::parse(path, &read_bytes(path)?)
}

fn scan_from_columns(path: &Path, header: &PcdHeader, columns: Columns) -> Result<Scan, DatasetError> {
    let mut columns = columns.into_iter();
    let (mut xs, mut ys, mut zs) = (Vec::new(), Vec::new(), Vec::new());
    let mut labels = None;
    let mut fields = BTreeMap::new();
    for field in &header.fields {
        for element in 0..field.count {
            let column = columns.next().unwrap_or_default();
            let name = field.name.as_str();
            match name {
                "_" => {}
                _ if field.count > 1 => {
                    fields.insert(format!("{name}_{element}"), to_f32(&column));
                }
                "x" => xs = column,
                "y" => ys = column,
                "z" => zs = column,
                "label" => labels = Some(to_labels(path, &column)?),
                _ if field.is_packed_colour() => {
                    let channels: &[(&str, u32)] = if name == "rgba" {
                        &[("r", 16), ("g", 8), ("b", 0), ("a", 24)]
                    } else {
                        &[("r", 16), ("g", 8), ("b", 0)]
                    };
                    for &(channel, shift) in channels {
                        let values = column.iter().map(|&bits| ((bits as u32 >> shift) & 0xFF) as f32).collect();
                        fields.insert(channel.to_string(), values);
                    }
                }
                _ => {
                    fields.insert(name.to_string(), to_f32(&column));
                }
            }
        }
    }
    let points = xs.iter().zip(&ys).zip(&zs).map(|((&x, &y), &z)| [x as f32, y as f32, z as f32]).collect();
    let mut scan = Scan::in_map_frame(points, header.origin());
    scan.labels = labels;
    scan.fields = fields;
    Ok(scan)
}

fn to_f32(column: &[f64]) -> Vec<f32> {
    column.iter().map(|&v| v as f32).collect()
}

fn to_labels(path: &Path, column: &[f64]) -> Result<Vec<u32>, DatasetError> {
    column
        .iter()
        .enumerate()
        .map(|(point, &value)| {
            if value >= 0.0 && value <= u32::MAX as f64 && value.fract() == 0.0 {
                Ok(value as u32)
            } else {
                Err(DatasetError::BadLabel { path: path.to_path_buf(), point, value })
            }
        })
        .collect()
}

#[cfg(test)]
mod tests;
