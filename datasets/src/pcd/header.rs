//! The text header of a PCD file (v0.5 and v0.7): which fields each point has,
//! how many points there are, the viewpoint, and how the data is encoded.

use std::path::Path;

use crate::error::{parse_number, DatasetError};

/// The numeric kind of a field (`TYPE` letter).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScalarKind {
    /// `F`: IEEE float, 4 or 8 bytes.
    Float,
    /// `U`: unsigned integer, 1, 2, 4 or 8 bytes.
    Unsigned,
    /// `I`: signed integer, 1, 2, 4 or 8 bytes.
    Signed,
}

impl ScalarKind {
    pub fn letter(self) -> char {
        match self {
            ScalarKind::Float => 'F',
            ScalarKind::Unsigned => 'U',
            ScalarKind::Signed => 'I',
        }
    }
}

/// How the point data after the header is stored (`DATA` line).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PcdEncoding {
    /// One text row per point.
    Ascii,
    /// Packed little-endian records, one per point.
    Binary,
    /// LZF-compressed, one column per field ("structure of arrays").
    BinaryCompressed,
}

impl PcdEncoding {
    pub fn keyword(self) -> &'static str {
        match self {
            PcdEncoding::Ascii => "ascii",
            PcdEncoding::Binary => "binary",
            PcdEncoding::BinaryCompressed => "binary_compressed",
        }
    }
}

/// One declared field: name, numeric type and number of elements per point.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PcdField {
    pub name: String,
    pub kind: ScalarKind,
    /// Bytes per element.
    pub size: usize,
    /// Elements per point (`COUNT`).
    pub count: usize,
}

impl PcdField {
    /// Bytes this field takes in one binary point record.
    pub fn byte_len(&self) -> usize {
        self.size * self.count
    }

    /// PCL's `rgb`/`rgba`: a 4-byte field whose bits are packed 8-bit channels.
    pub fn is_packed_colour(&self) -> bool {
        (self.name == "rgb" || self.name == "rgba") && self.size == 4 && self.count == 1
    }
}

/// Far above any PCL point type (the largest descriptors have a few hundred
/// values); a larger COUNT is a corrupt header, not a point cloud.
pub const MAX_VALUES_PER_POINT: usize = 1 << 16;

/// A parsed PCD header and where the point data starts in the file.
#[derive(Clone, Debug, PartialEq)]
pub struct PcdHeader {
    pub version: Option<String>,
    pub fields: Vec<PcdField>,
    pub width: usize,
    pub height: usize,
    /// `tx ty tz qw qx qy qz`: the sensor pose the points were taken from.
    pub viewpoint: [f64; 7],
    pub points: usize,
    pub encoding: PcdEncoding,
    /// Byte offset of the first data byte (just after the `DATA` line).
    pub data_offset: usize,
    /// Number of text lines up to and including the `DATA` line.
    pub header_lines: usize,
}

impl PcdHeader {
    /// Bytes of one point record in the binary encodings.
    pub fn point_size(&self) -> usize {
        self.fields.iter().map(PcdField::byte_len).sum()
    }

    /// Values per point in the ASCII encoding.
    pub fn values_per_point(&self) -> usize {
        self.fields.iter().map(|f| f.count).sum()
    }

    /// The sensor position: the translation of `VIEWPOINT`.
    pub fn origin(&self) -> [f64; 3] {
        [self.viewpoint[0], self.viewpoint[1], self.viewpoint[2]]
    }

    pub fn field(&self, name: &str) -> Option<&PcdField> {
        self.fields.iter().find(|f| f.name == name)
    }

    /// Parses the header at the start of `bytes`; `path` is only used in errors.
    pub fn parse(path: &Path, bytes: &[u8]) -> Result<PcdHeader, DatasetError> {
        if bytes.is_empty() {
            return Err(DatasetError::EmptyFile { path: path.to_path_buf() });
        }
        let mut raw = RawHeader::default();
        let mut offset = 0;
        let mut line_no = 0;
        while offset < bytes.len() {
            let end = bytes[offset..].iter().position(|&b| b == b'\n').map_or(bytes.len(), |i| offset + i);
            line_no += 1;
            let line = std::str::from_utf8(&bytes[offset..end])
                .map_err(|_| DatasetError::syntax(path, line_no, "header line is not text"))?;
            offset = (end + 1).min(bytes.len());
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let mut tokens = line.split_whitespace();
            let keyword = tokens.next().unwrap_or_default();
            let values: Vec<&str> = tokens.collect();
            if raw.take(path, line_no, keyword, values)? {
                return raw.finish(path, offset, line_no);
            }
        }
        Err(DatasetError::MissingHeaderField { path: path.to_path_buf(), keyword: "DATA" })
    }
}

/// Header lines as found, before they are checked against each other.
#[derive(Default)]
struct RawHeader {
    version: Option<String>,
    fields: Option<(usize, Vec<String>)>,
    sizes: Option<(usize, Vec<usize>)>,
    kinds: Option<(usize, Vec<ScalarKind>)>,
    counts: Option<(usize, Vec<usize>)>,
    width: Option<usize>,
    height: Option<usize>,
    viewpoint: Option<[f64; 7]>,
    points: Option<(usize, usize)>,
    encoding: Option<PcdEncoding>,
}

impl RawHeader {
    /// Records one header line; returns true at the `DATA` line, which ends the header.
    fn take(&mut self, path: &Path, line: usize, keyword: &str, values: Vec<&str>) -> Result<bool, DatasetError> {
        match keyword {
            "VERSION" => self.version = Some(values.join(" ")),
            // v0.5 files may call the field list COLUMNS.
            "FIELDS" | "COLUMNS" => {
                if values.is_empty() {
                    return Err(DatasetError::syntax(path, line, "FIELDS lists no field"));
                }
                self.fields = Some((line, values.iter().map(|s| s.to_string()).collect()));
            }
            "SIZE" => self.sizes = Some((line, parse_all(path, line, &values, parse_count)?)),
            "COUNT" => self.counts = Some((line, parse_all(path, line, &values, parse_count)?)),
            "TYPE" => self.kinds = Some((line, parse_all(path, line, &values, parse_kind)?)),
            "WIDTH" => self.width = Some(parse_single(path, line, keyword, &values)?),
            "HEIGHT" => self.height = Some(parse_single(path, line, keyword, &values)?),
            "POINTS" => self.points = Some((line, parse_single(path, line, keyword, &values)?)),
            "VIEWPOINT" => {
                if values.len() != 7 {
                    return Err(DatasetError::TokenCount {
                        path: path.to_path_buf(),
                        line,
                        expected: 7,
                        found: values.len(),
                    });
                }
                let mut viewpoint = [0.0; 7];
                for (slot, token) in viewpoint.iter_mut().zip(&values) {
                    *slot = parse_number(path, line, token)?;
                }
                self.viewpoint = Some(viewpoint);
            }
            "DATA" => {
                let kind = values.first().copied().unwrap_or_default();
                self.encoding = Some(match kind.to_ascii_lowercase().as_str() {
                    "ascii" => PcdEncoding::Ascii,
                    "binary" => PcdEncoding::Binary,
                    "binary_compressed" => PcdEncoding::BinaryCompressed,
                    _ => {
                        return Err(DatasetError::UnknownDataKind {
                            path: path.to_path_buf(),
                            line,
                            kind: kind.to_string(),
                        })
                    }
                });
                return Ok(true);
            }
            other => {
                return Err(DatasetError::syntax(path, line, format!("unknown PCD header keyword `{other}`")));
            }
        }
        Ok(false)
    }

    fn finish(self, path: &Path, data_offset: usize, header_lines: usize) -> Result<PcdHeader, DatasetError> {
        let missing = |keyword| DatasetError::MissingHeaderField { path: path.to_path_buf(), keyword };
        let (fields_line, names) = self.fields.ok_or_else(|| missing("FIELDS"))?;
        let (sizes_line, sizes) = self.sizes.ok_or_else(|| missing("SIZE"))?;
        let n = names.len();
        let check_len = |line: usize, keyword: &str, len: usize| {
            if len == n {
                Ok(())
            } else {
                Err(DatasetError::syntax(path, line, format!("{keyword} has {len} entries for {n} FIELDS")))
            }
        };
        check_len(sizes_line, "SIZE", sizes.len())?;
        // v0.5 files may omit TYPE (all floats) and COUNT (one element each).
        let (kinds_line, kinds) = self.kinds.unwrap_or((sizes_line, vec![ScalarKind::Float; n]));
        check_len(kinds_line, "TYPE", kinds.len())?;
        let (counts_line, counts) = self.counts.unwrap_or((sizes_line, vec![1; n]));
        check_len(counts_line, "COUNT", counts.len())?;

        let mut fields = Vec::with_capacity(n);
        for (((name, size), kind), count) in names.into_iter().zip(sizes).zip(kinds).zip(counts) {
            let supported = match kind {
                ScalarKind::Float => size == 4 || size == 8,
                ScalarKind::Unsigned | ScalarKind::Signed => matches!(size, 1 | 2 | 4 | 8),
            };
            if !supported {
                return Err(DatasetError::syntax(
                    path,
                    kinds_line,
                    format!("field `{name}`: TYPE {} with SIZE {size} is not a PCD number type", kind.letter()),
                ));
            }
            if count == 0 || count > MAX_VALUES_PER_POINT {
                return Err(DatasetError::syntax(
                    path,
                    counts_line,
                    format!("field `{name}` has COUNT {count} (expected 1..={MAX_VALUES_PER_POINT})"),
                ));
            }
            // `_` is PCL's padding field and may repeat; any other name must be unique.
            if name != "_" && fields.iter().any(|f: &PcdField| f.name == name) {
                return Err(DatasetError::syntax(path, fields_line, format!("field `{name}` appears twice")));
            }
            fields.push(PcdField { name, kind, size, count });
        }
        let values_per_point: usize = fields.iter().map(|f| f.count).sum();
        if values_per_point > MAX_VALUES_PER_POINT {
            return Err(DatasetError::syntax(
                path,
                counts_line,
                format!("{values_per_point} values per point (at most {MAX_VALUES_PER_POINT})"),
            ));
        }
        for axis in ["x", "y", "z"] {
            match fields.iter().find(|f| f.name == axis) {
                None => {
                    return Err(DatasetError::syntax(path, fields_line, format!("FIELDS has no `{axis}`")));
                }
                Some(f) if f.count != 1 => {
                    return Err(DatasetError::syntax(
                        path,
                        counts_line,
                        format!("field `{axis}` has COUNT {}", f.count),
                    ));
                }
                Some(_) => {}
            }
        }

        let height = self.height.unwrap_or(1);
        let points = match (self.points, self.width) {
            (Some((line, points)), Some(width)) => {
                if width.checked_mul(height) != Some(points) {
                    return Err(DatasetError::syntax(
                        path,
                        line,
                        format!("POINTS {points} differs from WIDTH {width} x HEIGHT {height}"),
                    ));
                }
                points
            }
            (Some((_, points)), None) => points,
            (None, Some(width)) => {
                width.checked_mul(height).ok_or_else(|| DatasetError::invalid(path, "WIDTH x HEIGHT overflows"))?
            }
            (None, None) => return Err(missing("POINTS")),
        };
        let width = self.width.unwrap_or(points);
        Ok(PcdHeader {
            version: self.version,
            fields,
            width,
            height,
            viewpoint: self.viewpoint.unwrap_or([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
            points,
            encoding: self.encoding.ok_or_else(|| missing("DATA"))?,
            data_offset,
            header_lines,
        })
    }
}

fn parse_all<T>(
    path: &Path,
    line: usize,
    values: &[&str],
    parse: fn(&str) -> Option<T>,
) -> Result<Vec<T>, DatasetError> {
    values
        .iter()
        .map(|token| parse(token).ok_or_else(|| DatasetError::syntax(path, line, format!("bad value `{token}`"))))
        .collect()
}

fn parse_count(token: &str) -> Option<usize> {
    token.parse().ok()
}

fn parse_kind(token: &str) -> Option<ScalarKind> {
    match token {
        "F" => Some(ScalarKind::Float),
        "U" => Some(ScalarKind::Unsigned),
        "I" => Some(ScalarKind::Signed),
        _ => None,
    }
}

fn parse_single(path: &Path, line: usize, keyword: &str, values: &[&str]) -> Result<usize, DatasetError> {
    match values {
        [token] => {
            token.parse().map_err(|_| DatasetError::syntax(path, line, format!("{keyword} `{token}` is not a count")))
        }
        _ => Err(DatasetError::TokenCount { path: path.to_path_buf(), line, expected: 1, found: values.len() }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<PcdHeader, DatasetError> {
        PcdHeader::parse(Path::new("t.pcd"), text.as_bytes())
    }

    const GOOD: &str = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F U\n\
        COUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 1 2 3 1 0 0 0\nPOINTS 2\nDATA ascii\n1 2 3 4\n";

    #[test]
    fn parses_a_v07_header() {
        let h = parse(GOOD).expect("valid header");
        assert_eq!(h.fields.len(), 4);
        assert_eq!(h.fields[3], PcdField { name: "label".into(), kind: ScalarKind::Unsigned, size: 4, count: 1 });
        assert_eq!((h.points, h.width, h.height), (2, 2, 1));
        assert_eq!(h.origin(), [1.0, 2.0, 3.0]);
        assert_eq!(h.encoding, PcdEncoding::Ascii);
        assert_eq!(h.header_lines, 11);
        assert_eq!(&GOOD.as_bytes()[h.data_offset..], b"1 2 3 4\n");
        assert_eq!(h.point_size(), 16);
    }

    #[test]
    fn v05_header_without_type_count_viewpoint_defaults() {
        let h = parse("VERSION .5\nFIELDS x y z\nSIZE 4 4 4\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary\n")
            .expect("valid v0.5 header");
        assert!(h.fields.iter().all(|f| f.kind == ScalarKind::Float && f.count == 1));
        assert_eq!(h.viewpoint, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn inconsistent_headers_are_errors_with_lines() {
        let no_fields = GOOD.replace("FIELDS x y z label\n", "");
        assert!(matches!(parse(&no_fields), Err(DatasetError::MissingHeaderField { keyword: "FIELDS", .. })));
        let bad_kind = GOOD.replace("DATA ascii", "DATA zip");
        let err = parse(&bad_kind).expect_err("unknown DATA");
        assert!(matches!(&err, DatasetError::UnknownDataKind { line: 11, kind, .. } if kind == "zip"), "{err}");
        let short_size = GOOD.replace("SIZE 4 4 4 4", "SIZE 4 4 4");
        assert!(matches!(parse(&short_size), Err(DatasetError::Syntax { line: 4, .. })));
        let bad_points = GOOD.replace("POINTS 2", "POINTS 5");
        assert!(matches!(parse(&bad_points), Err(DatasetError::Syntax { line: 10, .. })));
        let half_float = GOOD.replace("SIZE 4 4 4 4", "SIZE 2 4 4 4");
        assert!(matches!(parse(&half_float), Err(DatasetError::Syntax { line: 5, .. })));
        let no_y = GOOD.replace("FIELDS x y z label", "FIELDS x q z label");
        assert!(matches!(parse(&no_y), Err(DatasetError::Syntax { line: 3, .. })));
        let huge_count = GOOD.replace("COUNT 1 1 1 1", "COUNT 1 1 1 18446744073709551615");
        assert!(matches!(parse(&huge_count), Err(DatasetError::Syntax { line: 6, .. })));
        let no_data = GOOD.replace("DATA ascii\n1 2 3 4\n", "");
        assert!(matches!(parse(&no_data), Err(DatasetError::MissingHeaderField { keyword: "DATA", .. })));
        assert!(matches!(parse("not a pcd"), Err(DatasetError::Syntax { line: 1, .. })));
        assert!(matches!(parse(""), Err(DatasetError::EmptyFile { .. })));
    }
}
