//! The library's error: what was wrong, naming the file, key or layer.

use std::path::PathBuf;

/// Everything [`crate`] can refuse.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration file, a `--set` override or a parameter value.
    #[error("{0}")]
    Config(String),
    /// A file that could not be read at all.
    #[error("cannot read {what} {}: {source}", path.display())]
    Read { what: &'static str, path: PathBuf, source: std::io::Error },
    #[error(transparent)]
    Map(#[from] mlmap_core::MapError),
    #[error(transparent)]
    Dataset(#[from] mlmap_datasets::DatasetError),
    #[error(transparent)]
    Sim(#[from] mlmap_sim::SyntheticError),
    /// The camera front end (`model:`) could not be loaded.
    #[cfg(feature = "frontend")]
    #[error("cannot load the segmentation network: {0}")]
    Frontend(#[from] mlmap_frontend::SegmenterError),
}

/// The library's result.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// An [`Error::Config`] from a format string.
macro_rules! config_error {
    ($($arg:tt)*) => { $crate::error::Error::Config(format!($($arg)*)) };
}

/// Returns an [`Error::Config`] from a format string.
macro_rules! fail {
    ($($arg:tt)*) => { return Err($crate::error::config_error!($($arg)*)) };
}

pub(crate) use {config_error, fail};
