//! A small, strict reader for 2-D NumPy `.npy` arrays (TartanAir depth and label images).
//!
//! Accepted: magic `\x93NUMPY`, format version 1.0, 2.0 or 3.0, a header dict with exactly the
//! keys `descr`, `fortran_order` (must be `False`) and `shape` (two dimensions, `(H, W)`), and
//! exactly `H · W` items after the header. Depth arrays must be `<f4` or `<f8` (converted to
//! `f32`); label arrays `|u1`, `<u2`, `<u4`, `<i4` or `<i8` (non-negative, fitting `u32`).
//! Anything else is an error naming the file.

use std::path::Path;

use crate::error::{read_bytes, DatasetError};

const MAGIC: &[u8; 6] = b"\x93NUMPY";

/// A decoded row-major 2-D array.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Array2<T> {
    pub height: usize,
    pub width: usize,
    pub data: Vec<T>,
}

/// What the header says: element type, shape and where the data starts.
#[derive(Clone, Debug, PartialEq)]
struct Header {
    descr: String,
    height: usize,
    width: usize,
    data_offset: usize,
}

/// Reads a float array (`<f4`, or `<f8` rounded to `f32`).
pub(crate) fn read_npy_f32(path: &Path) -> Result<Array2<f32>, DatasetError> {
    parse_npy_f32(path, &read_bytes(path)?)
}

/// Reads an integer label array.
pub(crate) fn read_npy_u32(path: &Path) -> Result<Array2<u32>, DatasetError> {
    parse_npy_u32(path, &read_bytes(path)?)
}

pub(crate) fn parse_npy_f32(path: &Path, bytes: &[u8]) -> Result<Array2<f32>, DatasetError> {
    let header = parse_header(path, bytes)?;
    let data = match header.descr.as_str() {
        "<f4" => items::<4, f32>(path, bytes, &header, f32::from_le_bytes)?,
        "<f8" => items::<8, f32>(path, bytes, &header, |b| f64::from_le_bytes(b) as f32)?,
        other => {
            return Err(DatasetError::invalid(
                path,
                format!("npy dtype `{other}` is not supported (expected <f4 or <f8)"),
            ))
        }
    };
    Ok(Array2 { height: header.height, width: header.width, data })
}

pub(crate) fn parse_npy_u32(path: &Path, bytes: &[u8]) -> Result<Array2<u32>, DatasetError> {
    let header = parse_header(path, bytes)?;
    let wide: Vec<i64> = match header.descr.as_str() {
        "|u1" => items::<1, i64>(path, bytes, &header, |b| b[0] as i64)?,
        "<u2" => items::<2, i64>(path, bytes, &header, |b| u16::from_le_bytes(b) as i64)?,
        "<u4" => items::<4, i64>(path, bytes, &header, |b| u32::from_le_bytes(b) as i64)?,
        "<i4" => items::<4, i64>(path, bytes, &header, |b| i32::from_le_bytes(b) as i64)?,
        "<i8" => items::<8, i64>(path, bytes, &header, i64::from_le_bytes)?,
        other => {
            return Err(DatasetError::invalid(
                path,
                format!("npy dtype `{other}` is not a label type (expected |u1, <u2, <u4, <i4 or <i8)"),
            ))
        }
    };
    let mut data = Vec::with_capacity(wide.len());
    for (i, v) in wide.into_iter().enumerate() {
        let label = u32::try_from(v)
            .map_err(|_| DatasetError::invalid(path, format!("item {i} is {v}, not a label in 0..=4294967295")))?;
        data.push(label);
    }
    Ok(Array2 { height: header.height, width: header.width, data })
}

/// Decodes the `H · W` items of `N` bytes each after the header; the file must end right after them.
fn items<const N: usize, T>(
    path: &Path,
    bytes: &[u8],
    header: &Header,
    decode: impl Fn([u8; N]) -> T,
) -> Result<Vec<T>, DatasetError> {
    let count = header
        .height
        .checked_mul(header.width)
        .and_then(|c| c.checked_mul(N))
        .ok_or_else(|| DatasetError::invalid(path, "npy shape is too large"))?;
    let data = &bytes[header.data_offset..];
    if data.len() < count {
        return Err(DatasetError::Truncated {
            path: path.to_path_buf(),
            what: "npy array data",
            expected: (header.data_offset + count) as u64,
            actual: bytes.len() as u64,
        });
    }
    if data.len() > count {
        return Err(DatasetError::invalid(
            path,
            format!("npy file has {} bytes after the {count}-byte array data", data.len() - count),
        ));
    }
    Ok(data.chunks_exact(N).map(|c| decode(c.try_into().expect("chunk of N bytes"))).collect())
}

fn parse_header(path: &Path, bytes: &[u8]) -> Result<Header, DatasetError> {
    let truncated = |expected: usize| DatasetError::Truncated {
        path: path.to_path_buf(),
        what: "npy header",
        expected: expected as u64,
        actual: bytes.len() as u64,
    };
    let n = bytes.len().min(MAGIC.len());
    if bytes[..n] != MAGIC[..n] {
        return Err(DatasetError::invalid(path, "not a .npy file (bad magic)"));
    }
    if bytes.len() < 10 {
        return Err(truncated(10));
    }
    let (major, minor) = (bytes[6], bytes[7]);
    let (length_bytes, start) = match (major, minor) {
        (1, 0) => (2, 10),
        (2, 0) | (3, 0) => (4, 12),
        _ => return Err(DatasetError::invalid(path, format!("npy format version {major}.{minor} is not supported"))),
    };
    if bytes.len() < start {
        return Err(truncated(start));
    }
    let header_len = if length_bytes == 2 {
        u16::from_le_bytes([bytes[8], bytes[9]]) as usize
    } else {
        u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize
    };
    let data_offset = start + header_len;
    if bytes.len() < data_offset {
        return Err(truncated(data_offset));
    }
    let text = std::str::from_utf8(&bytes[start..data_offset])
        .map_err(|_| DatasetError::invalid(path, "npy header is not text"))?;
    let (descr, fortran_order, shape) =
        parse_dict(text).map_err(|message| DatasetError::invalid(path, format!("npy header: {message}")))?;
    if fortran_order {
        return Err(DatasetError::invalid(path, "npy array is in Fortran order (only C order is supported)"));
    }
    let [height, width] = shape[..] else {
        return Err(DatasetError::invalid(path, format!("npy shape {shape:?} is not 2-D (H, W)")));
    };
    Ok(Header { descr, height, width, data_offset })
}

/// Parses `{'descr': '<f4', 'fortran_order': False, 'shape': (480, 640), }` (any key order,
/// optional trailing comma, trailing spaces and newline).
fn parse_dict(text: &str) -> Result<(String, bool, Vec<usize>), String> {
    let mut p = Parser { rest: text.trim_end_matches([' ', '\n', '\0']) };
    p.expect('{')?;
    let (mut descr, mut fortran_order, mut shape) = (None, None, None);
    loop {
        p.skip_ws();
        if p.eat('}') {
            break;
        }
        let key = p.quoted()?;
        p.expect(':')?;
        match key.as_str() {
            "descr" if descr.is_none() => descr = Some(p.quoted()?),
            "fortran_order" if fortran_order.is_none() => fortran_order = Some(p.boolean()?),
            "shape" if shape.is_none() => shape = Some(p.tuple()?),
            _ => return Err(format!("unexpected or repeated key `{key}`")),
        }
        p.skip_ws();
        if !p.eat(',') {
            p.expect('}')?;
            break;
        }
    }
    p.skip_ws();
    if !p.rest.is_empty() {
        return Err(format!("unexpected text `{}` after the dict", p.rest));
    }
    match (descr, fortran_order, shape) {
        (Some(d), Some(f), Some(s)) => Ok((d, f, s)),
        (None, _, _) => Err("no `descr` key".to_string()),
        (_, None, _) => Err("no `fortran_order` key".to_string()),
        (_, _, None) => Err("no `shape` key".to_string()),
    }
}

struct Parser<'a> {
    rest: &'a str,
}

impl Parser<'_> {
    fn skip_ws(&mut self) {
        self.rest = self.rest.trim_start();
    }

    fn eat(&mut self, c: char) -> bool {
        self.skip_ws();
        match self.rest.strip_prefix(c) {
            Some(rest) => {
                self.rest = rest;
                true
            }
            None => false,
        }
    }

    fn expect(&mut self, c: char) -> Result<(), String> {
        if self.eat(c) {
            Ok(())
        } else {
            Err(format!("expected `{c}` at `{}`", self.rest.chars().take(20).collect::<String>()))
        }
    }

    fn quoted(&mut self) -> Result<String, String> {
        self.skip_ws();
        let quote = self.rest.chars().next().filter(|&c| c == '\'' || c == '"').ok_or("expected a quoted string")?;
        let body = &self.rest[1..];
        let end = body.find(quote).ok_or("unterminated string")?;
        let value = body[..end].to_string();
        self.rest = &body[end + 1..];
        Ok(value)
    }

    fn boolean(&mut self) -> Result<bool, String> {
        self.skip_ws();
        for (word, value) in [("True", true), ("False", false)] {
            if let Some(rest) = self.rest.strip_prefix(word) {
                self.rest = rest;
                return Ok(value);
            }
        }
        Err("expected True or False".to_string())
    }

    fn tuple(&mut self) -> Result<Vec<usize>, String> {
        self.expect('(')?;
        let mut dims = Vec::new();
        loop {
            self.skip_ws();
            if self.eat(')') {
                return Ok(dims);
            }
            let digits = self.rest.find(|c: char| !c.is_ascii_digit()).unwrap_or(self.rest.len());
            if digits == 0 {
                return Err("expected a dimension".to_string());
            }
            dims.push(self.rest[..digits].parse().map_err(|_| "dimension too large".to_string())?);
            self.rest = &self.rest[digits..];
            if !self.eat(',') {
                self.expect(')')?;
                return Ok(dims);
            }
        }
    }
}

/// Builds a version-1.0 `.npy` file image of a C-order `(H, W)` array.
pub(crate) fn npy_bytes(descr: &str, shape: (usize, usize), data: &[u8]) -> Vec<u8> {
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': ({}, {}), }}", shape.0, shape.1);
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = MAGIC.to_vec();
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(data);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f32_bytes(values: &[f32]) -> Vec<u8> {
        values.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    #[test]
    fn reads_f4_and_f8_and_labels() {
        let p = Path::new("d.npy");
        let a = parse_npy_f32(p, &npy_bytes("<f4", (2, 3), &f32_bytes(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.5]))).unwrap();
        assert_eq!((a.height, a.width), (2, 3));
        assert_eq!(a.data, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.5]);
        let f8: Vec<u8> = [0.25f64, -1.0].iter().flat_map(|v| v.to_le_bytes()).collect();
        assert_eq!(parse_npy_f32(p, &npy_bytes("<f8", (1, 2), &f8)).unwrap().data, vec![0.25, -1.0]);
        assert_eq!(parse_npy_u32(p, &npy_bytes("|u1", (1, 3), &[0, 7, 255])).unwrap().data, vec![0, 7, 255]);
        let i8s: Vec<u8> = [3i64, 200].iter().flat_map(|v| v.to_le_bytes()).collect();
        assert_eq!(parse_npy_u32(p, &npy_bytes("<i8", (2, 1), &i8s)).unwrap().data, vec![3, 200]);
    }

    #[test]
    fn version_2_and_key_order_and_empty_trailing_comma() {
        let header = "{'shape': (1, 1), 'fortran_order': False, 'descr': '<f4'}\n";
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&[2, 0]);
        bytes.extend_from_slice(&(header.len() as u32).to_le_bytes());
        bytes.extend_from_slice(header.as_bytes());
        bytes.extend_from_slice(&2.5f32.to_le_bytes());
        assert_eq!(parse_npy_f32(Path::new("v2.npy"), &bytes).unwrap().data, vec![2.5]);
    }

    /// `bytes` with the first occurrence of `from` replaced by the equally long `to`.
    fn replace(bytes: &[u8], from: &str, to: &str) -> Vec<u8> {
        assert_eq!(from.len(), to.len());
        let at = bytes.windows(from.len()).position(|w| w == from.as_bytes()).expect("pattern present");
        let mut out = bytes.to_vec();
        out[at..at + to.len()].copy_from_slice(to.as_bytes());
        out
    }

    #[test]
    fn rejects_everything_else_naming_the_file() {
        let p = Path::new("some/dir/bad.npy");
        let good = npy_bytes("<f4", (2, 2), &f32_bytes(&[1.0; 4]));
        let check = |bytes: &[u8], needle: &str| {
            let err = parse_npy_f32(p, bytes).expect_err(needle);
            let message = err.to_string();
            assert!(message.starts_with("some/dir/bad.npy"), "{message}");
            assert!(message.contains(needle), "`{needle}` not in {message}");
            assert_eq!(err.path(), p);
        };
        let mut bad_magic = good.clone();
        bad_magic[1] = b'X';
        check(&bad_magic, "bad magic");
        check(b"PK\x03", "bad magic");
        check(&npy_bytes("<i4", (2, 2), &[0; 16]), "<i4");
        check(&npy_bytes(">f4", (2, 2), &[0; 16]), ">f4");
        check(&good[..good.len() - 1], "needs");
        check(&good[..20], "npy header needs");
        check(&good[..7], "npy header needs");
        let mut extra = good.clone();
        extra.push(0);
        check(&extra, "after the");
        let mut version = good.clone();
        version[6] = 4;
        check(&version, "version 4.0");
        let fortran = replace(&good, "False", "True ");
        check(&fortran, "Fortran");
        let three_d = replace(&good, "(2, 2), ", "(1,1,4),");
        check(&three_d, "not 2-D");
        let junk = replace(&good, "'shape'", "'shapx'");
        check(&junk, "shapx");
        assert!(parse_npy_u32(p, &npy_bytes("<f4", (1, 1), &[0; 4])).is_err());
        let negative: Vec<u8> = (-1i32).to_le_bytes().to_vec();
        assert!(parse_npy_u32(p, &npy_bytes("<i4", (1, 1), &negative)).unwrap_err().to_string().contains("-1"));
    }
}
