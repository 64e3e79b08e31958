//! The one error type of the readers. Every message names the offending file and
//! says what is wrong with it: the line for text formats, expected and actual byte
//! counts for binary ones.

use std::path::{Path, PathBuf};

/// What went wrong while reading (or writing) a dataset file.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    #[error("{}: file is empty", path.display())]
    EmptyFile { path: PathBuf },

    /// A text line that does not parse (PCD header, YAML, ...).
    #[error("{}:{line}: {message}", path.display())]
    Syntax { path: PathBuf, line: usize, message: String },

    #[error("{}: PCD header has no {keyword} line", path.display())]
    MissingHeaderField { path: PathBuf, keyword: &'static str },

    #[error(
        "{}:{line}: unknown DATA kind `{kind}` (expected ascii, binary or binary_compressed)",
        path.display()
    )]
    UnknownDataKind { path: PathBuf, line: usize, kind: String },

    #[error("{}:{line}: expected {expected} values, found {found}", path.display())]
    TokenCount { path: PathBuf, line: usize, expected: usize, found: usize },

    #[error("{}:{line}: `{token}` is not a number", path.display())]
    NotANumber { path: PathBuf, line: usize, token: String },

    #[error("{}: ASCII data has {found} point rows, the header declares {expected}", path.display())]
    MissingRows { path: PathBuf, expected: usize, found: usize },

    #[error("{}: {what} needs {expected} bytes, the file has {actual}", path.display())]
    Truncated { path: PathBuf, what: &'static str, expected: u64, actual: u64 },

    #[error(
        "{}: {what} is {size} bytes, not a multiple of the {record}-byte record",
        path.display()
    )]
    SizeNotMultiple { path: PathBuf, what: &'static str, size: u64, record: u64 },

    #[error("{}: binary_compressed data is corrupt: {message}", path.display())]
    Decompression { path: PathBuf, message: String },

    #[error("{}: point {point} has label {value}, not an integer in 0..=4294967295", path.display())]
    BadLabel { path: PathBuf, point: usize, value: f64 },

    #[error("{}: {labels} labels for {points} points", path.display())]
    LabelCount { path: PathBuf, labels: usize, points: usize },

    #[error(
        "{}: scan {scan} needs pose line {line}, the file has {available} lines",
        path.display()
    )]
    MissingPose { path: PathBuf, scan: usize, line: usize, available: usize },

    #[error("{}: no `{key}` line", path.display())]
    MissingEntry { path: PathBuf, key: &'static str },

    #[error("{}: no scan {index} (the source has {len})", path.display())]
    ScanIndex { path: PathBuf, index: usize, len: usize },

    /// Content that parses but makes no sense (a PCD without `x`, an invalid label file, ...).
    #[error("{}: {message}", path.display())]
    Invalid { path: PathBuf, message: String },

    #[error("{}: cannot write: {reason}", path.display())]
    Unwritable { path: PathBuf, reason: String },
}

impl DatasetError {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        DatasetError::Io { path: path.to_path_buf(), source }
    }

    pub(crate) fn syntax(path: &Path, line: usize, message: impl Into<String>) -> Self {
        DatasetError::Syntax { path: path.to_path_buf(), line, message: message.into() }
    }

    pub(crate) fn invalid(path: &Path, message: impl Into<String>) -> Self {
        DatasetError::Invalid { path: path.to_path_buf(), message: message.into() }
    }

    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            DatasetError::Io { path, .. }
            | DatasetError::EmptyFile { path }
            | DatasetError::Syntax { path, .. }
            | DatasetError::MissingHeaderField { path, .. }
            | DatasetError::UnknownDataKind { path, .. }
            | DatasetError::TokenCount { path, .. }
            | DatasetError::NotANumber { path, .. }
            | DatasetError::MissingRows { path, .. }
            | DatasetError::Truncated { path, .. }
            | DatasetError::SizeNotMultiple { path, .. }
            | DatasetError::Decompression { path, .. }
            | DatasetError::BadLabel { path, .. }
            | DatasetError::LabelCount { path, .. }
            | DatasetError::MissingPose { path, .. }
            | DatasetError::MissingEntry { path, .. }
            | DatasetError::ScanIndex { path, .. }
            | DatasetError::Invalid { path, .. }
            | DatasetError::Unwritable { path, .. } => path,
        }
    }
}

/// Reads a whole file, turning an I/O failure into an error that names it.
pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>, DatasetError> {
    std::fs::read(path).map_err(|e| DatasetError::io(path, e))
}

/// Reads a whole text file; an empty or non-UTF-8 file is an error.
pub(crate) fn read_text(path: &Path) -> Result<String, DatasetError> {
    let bytes = read_bytes(path)?;
    if bytes.is_empty() {
        return Err(DatasetError::EmptyFile { path: path.to_path_buf() });
    }
    String::from_utf8(bytes).map_err(|e| {
        let line = 1 + e.as_bytes()[..e.utf8_error().valid_up_to()].iter().filter(|&&b| b == b'\n').count();
        DatasetError::syntax(path, line, "not UTF-8 text")
    })
}

/// Parses one whitespace-separated number of a text format.
pub(crate) fn parse_number(path: &Path, line: usize, token: &str) -> Result<f64, DatasetError> {
    token.parse::<f64>().map_err(|_| DatasetError::NotANumber {
        path: path.to_path_buf(),
        line,
        token: token.to_string(),
    })
}

/// Parses a line of exactly `N` numbers (KITTI poses and calibration).
pub(crate) fn parse_exact_numbers<const N: usize>(
    path: &Path,
    line: usize,
    text: &str,
) -> Result<[f64; N], DatasetError> {
    let tokens: Vec<&str> = text.split_whitespace().collect();
    if tokens.len() != N {
        return Err(DatasetError::TokenCount { path: path.to_path_buf(), line, expected: N, found: tokens.len() });
    }
    let mut out = [0.0; N];
    for (slot, token) in out.iter_mut().zip(tokens) {
        *slot = parse_number(path, line, token)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_file_and_the_problem() {
        let path = Path::new("some/dir/scan_3.pcd");
        let err = DatasetError::TokenCount { path: path.into(), line: 14, expected: 4, found: 3 };
        assert_eq!(err.to_string(), "some/dir/scan_3.pcd:14: expected 4 values, found 3");
        let err =
            DatasetError::Truncated { path: path.into(), what: "binary point data", expected: 56000, actual: 100 };
        assert!(err.to_string().contains("56000") && err.to_string().contains("100"));
        assert_eq!(err.path(), path);
    }

    #[test]
    fn exact_numbers_reject_too_many_and_too_few_and_words() {
        let p = Path::new("poses.txt");
        assert_eq!(parse_exact_numbers::<2>(p, 1, " 1 2.5 ").ok(), Some([1.0, 2.5]));
        assert!(matches!(
            parse_exact_numbers::<2>(p, 3, "1 2 3"),
            Err(DatasetError::TokenCount { line: 3, found: 3, .. })
        ));
        assert!(matches!(parse_exact_numbers::<2>(p, 4, "1 abc"), Err(DatasetError::NotANumber { line: 4, .. })));
    }
}
