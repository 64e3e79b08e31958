//! Labelling configurations as YAML data files.
//!
//! One file holds the elevation-map parameters, the filter-chain parameters
//! and the projection options, with the original parameter names. The four
//! filter configs of the original workspace are shipped under
//! `config/labeling/` of the repository and built into the crate
//! ([`LabelingConfig::builtin`]). Every section rejects unknown keys; the
//! error names the key and the file.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::elevation_map::ElevationMapParams;
use crate::error::{LabelingError, Result};
use crate::projection::ProjectionOptions;
use crate::traversability::TraversabilityParams;

/// A complete labelling configuration.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabelingConfig {
    /// Omitted keys take the TartanAir values.
    #[serde(default)]
    pub elevation_map: ElevationMapParams,
    pub traversability: TraversabilityParams,
    #[serde(default)]
    pub projection: ProjectionOptions,
}

/// Names accepted by [`LabelingConfig::builtin`], one per shipped file.
pub const BUILTIN_CONFIG_NAMES: [&str; 6] = ["tartan_air", "kitti", "kitti_06", "kitti_07", "kitti_09", "robot"];

const BUILTIN_LIST: &str = "tartan_air, kitti, kitti_06, kitti_07, kitti_09, robot";

fn builtin_text(name: &str) -> Option<&'static str> {
    Some(match name {
        "tartan_air" => include_str!("../../config/labeling/tartan_air.yaml"),
        "kitti" => include_str!("../../config/labeling/kitti.yaml"),
        "kitti_06" => include_str!("../../config/labeling/kitti_06.yaml"),
        "kitti_07" => include_str!("../../config/labeling/kitti_07.yaml"),
        "kitti_09" => include_str!("../../config/labeling/kitti_09.yaml"),
        "robot" => include_str!("../../config/labeling/robot.yaml"),
        _ => return None,
    })
}

impl LabelingConfig {
    /// Parses and validates YAML text; `source` names it in errors (usually the file path).
    pub fn from_yaml_str(text: &str, source: impl AsRef<Path>) -> Result<Self> {
        let path = source.as_ref().to_path_buf();
        let config: LabelingConfig = serde_yaml_ng::from_str(text)
            .map_err(|source| LabelingError::ConfigParse { path: path.clone(), source })?;
        config.validate().map_err(|e| LabelingError::ConfigInvalid { path, source: Box::new(e) })?;
        Ok(config)
    }

    /// Reads, parses and validates a YAML file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|source| LabelingError::ConfigIo { path: path.to_path_buf(), source })?;
        Self::from_yaml_str(&text, path)
    }

    /// One of the shipped configs by name (see [`BUILTIN_CONFIG_NAMES`]).
    pub fn builtin(name: &str) -> Result<Self> {
        let text =
            builtin_text(name).ok_or_else(|| LabelingError::UnknownBuiltinConfig(name.to_string(), BUILTIN_LIST))?;
        Self::from_yaml_str(text, PathBuf::from(format!("config/labeling/{name}.yaml")))
    }

    pub fn validate(&self) -> Result<()> {
        self.elevation_map.validate()?;
        self.traversability.validate()?;
        self.projection.validate()
    }
}
