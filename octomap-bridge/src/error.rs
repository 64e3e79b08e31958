//! The one error type of the crate.

use std::io;
use std::path::PathBuf;

/// Everything that can go wrong when building, querying, saving or loading a tree.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Voxel edge lengths must be positive metres.
    #[error("octree resolution must be a finite number > 0, got {0}")]
    InvalidResolution(f64),

    /// Sensor-model parameters are probabilities; 0 and 1 would be infinite log-odds.
    #[error("sensor model parameter {name} must be a probability strictly between 0 and 1, got {value}")]
    InvalidProbability { name: &'static str, value: f64 },

    /// Log-odds must be finite numbers.
    #[error("log-odds must be finite, got {0}")]
    InvalidLogOdds(f32),

    /// The point is not finite or lies outside the volume a 16-level tree can address
    /// (about ±3.2 km at 0.1 m resolution).
    #[error("point ({x}, {y}, {z}) is outside the volume the octree can address")]
    OutOfBounds { x: f64, y: f64, z: f64 },

    /// OctoMap only colours nodes that exist; set the occupancy first.
    #[error("no node at ({x}, {y}, {z}) to colour; set its log-odds first")]
    NoNodeAt { x: f64, y: f64, z: f64 },

    /// The file could not be opened or read.
    #[error("cannot read {}: {source}", path.display())]
    Read { path: PathBuf, source: io::Error },

    /// The file could not be created or written.
    #[error("cannot write {}: {source}", path.display())]
    Write { path: PathBuf, source: io::Error },

    /// The file is not a well-formed OctoMap `.bt` / `.ot` file of the expected kind.
    #[error("{} is not a readable OctoMap file: {reason}", path.display())]
    Corrupt { path: PathBuf, reason: String },

    /// A well-formed file holding a tree type this crate does not bind.
    #[error("{} holds an octree of type {tree_type:?}, expected {expected}", path.display())]
    UnsupportedTreeType { path: PathBuf, tree_type: String, expected: &'static str },

    /// Tree data from memory (an `octomap_msgs/Octomap` message's `data`) that is not a
    /// well-formed body of the expected encoding.
    #[error("the {encoding} OctoMap tree data is not readable: {reason}")]
    CorruptData { encoding: &'static str, reason: String },

    /// liboctomap threw a C++ exception (for example out of memory).
    #[error("liboctomap failed while {action}: {message}")]
    Octomap { action: String, message: String },
}

impl Error {
    pub(crate) fn octomap(action: impl Into<String>, exception: cxx::Exception) -> Self {
        Error::Octomap { action: action.into(), message: exception.what().to_owned() }
    }
}
