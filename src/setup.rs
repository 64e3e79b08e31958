//! From a configuration to map parameters and a map; loading and saving maps.

use std::path::Path;

use crate::error::{config_error, Error, Result};
use mlmap_core::{Compat, Geometry, Map, MapParams, PrepareParams, SparseKernel};

use crate::config::RawConfig;
use crate::layers::Registry;

/// Map-wide parameters with the original names and code defaults.
pub fn map_params(cfg: &RawConfig) -> Result<MapParams> {
    let compat: Compat = cfg.str_or("compat", "exact").parse().map_err(|e| config_error!("parameter `compat`: {e}"))?;
    let block_depth = cfg.i64_or("block_depth", 4);
    let geometry = Geometry::new(cfg.f64_or("resolution", 0.1), u32::try_from(block_depth).unwrap_or(0))?;
    let kernel = SparseKernel::new(cfg.f64_or("sf2", 1.0), cfg.f64_or("ell", 1.0))?;
    let prepare = PrepareParams {
        ds_resolution: cfg.f64_or("ds_resolution", 0.1),
        free_resolution: cfg.f64_or("free_resolution", 0.5),
        max_range: cfg.f64_or("max_range", -1.0),
        compat,
    };
    prepare.validate()?;
    Ok(MapParams { geometry, kernel, prepare, seed: cfg.i64_or("seed", 0) as u64 })
}

/// An empty map with the configured layers of the built-in kinds.
pub fn new_map(cfg: &RawConfig) -> Result<Map> {
    new_map_with(cfg, &Registry::builtin())
}

/// An empty map whose layers may be of any kind in `registry`.
pub fn new_map_with(cfg: &RawConfig, registry: &Registry) -> Result<Map> {
    let params = map_params(cfg)?;
    let layers = registry.from_config(cfg, params.compat())?;
    Ok(Map::new(params, layers)?)
}

/// Loads a `.mlmap` file with layers of the built-in kinds.
pub fn load_map(path: &Path) -> Result<Map> {
    load_map_with(path, &Registry::builtin())
}

/// Loads a `.mlmap` file whose layers may be of any kind in `registry`.
pub fn load_map_with(path: &Path, registry: &Registry) -> Result<Map> {
    let bytes = std::fs::read(path).map_err(|source| Error::Read { what: "map", path: path.to_path_buf(), source })?;
    map_from_bytes(&bytes, path, registry)
}

/// A map from the bytes of a `.mlmap` file.
pub fn load_map_from_bytes(bytes: &[u8]) -> Result<Map> {
    map_from_bytes(bytes, Path::new("<memory>"), &Registry::builtin())
}

fn map_from_bytes(bytes: &[u8], path: &Path, registry: &Registry) -> Result<Map> {
    let file = mlmap_core::file::from_bytes(bytes, path)?;
    let compat = file.header.params.compat();
    let layers = file.header.layers.iter().map(|h| registry.from_header(h, compat)).collect::<Result<Vec<_>, _>>()?;
    Ok(Map::from_parts(file.header.params, layers, file.grids, file.header.scans)?)
}

/// Saves a map atomically.
pub fn save_map(map: &Map, path: &Path) -> Result<()> {
    mlmap_core::file::save(map, path)?;
    Ok(())
}
