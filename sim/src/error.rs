//! What can go wrong when building the synthetic world.

/// A configuration value that makes no sense; `field` is its YAML path
/// (e.g. `synthetic.lidar.beams`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SyntheticError {
    #[error("{field}: {reason}")]
    InvalidConfig { field: &'static str, reason: String },
}

impl SyntheticError {
    pub(crate) fn invalid(field: &'static str, reason: impl Into<String>) -> Self {
        SyntheticError::InvalidConfig { field, reason: reason.into() }
    }
}
