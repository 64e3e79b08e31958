//! Errors of the labelling crate.

use std::path::PathBuf;

/// Everything that can go wrong while building labels.
///
/// Bad input is reported, never panicked on: a wrong parameter names the
/// parameter, a size mismatch names both sizes, a config problem names the file.
#[derive(Debug, thiserror::Error)]
pub enum LabelingError {
    /// A parameter is outside its valid range.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter { name: &'static str, value: String, reason: &'static str },

    /// Two buffers that must agree in length do not.
    #[error("size mismatch for {what}: expected {expected}, got {actual}")]
    SizeMismatch { what: &'static str, expected: usize, actual: usize },

    /// A configuration file could not be read.
    #[error("cannot read config file {}: {source}", path.display())]
    ConfigIo { path: PathBuf, source: std::io::Error },

    /// A configuration file is not valid YAML for this crate (unknown key, wrong type, ...).
    #[error("config file {}: {source}", path.display())]
    ConfigParse { path: PathBuf, source: serde_yaml_ng::Error },

    /// A configuration file parsed but holds an invalid value.
    #[error("config file {}: {source}", path.display())]
    ConfigInvalid { path: PathBuf, source: Box<LabelingError> },

    /// No built-in configuration of that name.
    #[error("no built-in labelling config named `{0}` (known: {1})")]
    UnknownBuiltinConfig(String, &'static str),

    /// Writing an image failed.
    #[error("cannot write image {}: {source}", path.display())]
    Image { path: PathBuf, source: image::ImageError },
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, LabelingError>;

/// Checks that `value` is finite and strictly positive.
pub(crate) fn require_positive(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(LabelingError::InvalidParameter { name, value: value.to_string(), reason: "must be finite and > 0" })
    }
}

/// Checks that `value` is finite and not negative.
pub(crate) fn require_non_negative(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(LabelingError::InvalidParameter { name, value: value.to_string(), reason: "must be finite and >= 0" })
    }
}

/// Checks that two lengths agree.
pub(crate) fn require_len(what: &'static str, expected: usize, actual: usize) -> Result<()> {
    if expected == actual {
        Ok(())
    } else {
        Err(LabelingError::SizeMismatch { what, expected, actual })
    }
}
