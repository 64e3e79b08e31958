//! From a configuration to map parameters and a map; loading and saving maps.

use std::path::Path;

use anyhow::{Context, Result};
use mlmap_core::{Compat, Geometry, Map, MapParams, PrepareParams, SparseKernel};

use crate::config::RawConfig;
use crate::layers;

/// Map-wide parameters with the original names and code defaults.
pub fn map_params(cfg: &RawConfig) -> Result<MapParams> {
    let compat: Compat =
        cfg.str_or("compat", "exact").parse().map_err(|e| anyhow::anyhow!("parameter `compat`: {e}"))?;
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

/// An empty map with the configured layers.
pub fn new_map(cfg: &RawConfig) -> Result<Map> {
    crate::allocator::keep_freed_buffers();
    let params = map_params(cfg)?;
    let layers = layers::from_config(cfg, params.compat())?;
    Ok(Map::new(params, layers)?)
}

/// Loads a `.mlmap` file.
pub fn load_map(path: &Path) -> Result<Map> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read map {}", path.display()))?;
    map_from_bytes(&bytes, path)
}

/// A map from the bytes of a `.mlmap` file.
pub fn load_map_from_bytes(bytes: &[u8]) -> Result<Map> {
    map_from_bytes(bytes, Path::new("<memory>"))
}

fn map_from_bytes(bytes: &[u8], path: &Path) -> Result<Map> {
    crate::allocator::keep_freed_buffers();
    let file = mlmap_core::file::from_bytes(bytes, path)?;
    let compat = file.header.params.compat();
    let layers = file.header.layers.iter().map(|h| layers::from_header(h, compat)).collect::<Result<Vec<_>, _>>()?;
    Ok(Map::from_parts(file.header.params, layers, file.grids, file.header.scans)?)
}

/// Saves a map atomically.
pub fn save_map(map: &Map, path: &Path) -> Result<()> {
    mlmap_core::file::save(map, path)?;
    Ok(())
}
