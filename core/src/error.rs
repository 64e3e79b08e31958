//! Errors of the map core.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum MapError {
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter { name: String, reason: String },
    #[error("point ({x}, {y}, {z}) is outside the map's key range (±{limit_m:.1} m per axis at this resolution and block depth)")]
    OutOfRange { x: f64, y: f64, z: f64, limit_m: f64 },
    #[error("scan {scan}: {reason}")]
    BadScan { scan: u64, reason: String },
    #[error("layer `{layer}`: {reason}")]
    Layer { layer: String, reason: String },
    #[error("map file {path}: {reason}")]
    File { path: String, reason: String },
    #[error("io error on {path}: {source}")]
    Io { path: String, source: std::io::Error },
}

impl MapError {
    pub fn param(name: &str, reason: impl Into<String>) -> Self {
        MapError::InvalidParameter { name: name.to_string(), reason: reason.into() }
    }

    pub fn layer(layer: &str, reason: impl Into<String>) -> Self {
        MapError::Layer { layer: layer.to_string(), reason: reason.into() }
    }
}

pub type Result<T, E = MapError> = std::result::Result<T, E>;
