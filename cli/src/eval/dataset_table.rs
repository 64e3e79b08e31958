//! The traversability table for a configured dataset: image reprojection on
//! a world with dense ground truth (the synthetic world's camera frames), the
//! point-query rule on datasets with ground-truth labels (truth: the label
//! set's traversable classes; unlabelled points ignored).

use anyhow::{anyhow, Result};
use mlmap_core::Map;
use rayon::prelude::*;

use super::reprojection::{eval_reprojection, eval_traversability_points, TraversabilityTable};
use super::voxel::{cell_truth, eval_voxels, last_network_call, VoxelEvaluation};
use mlmap::config::RawConfig;
use mlmap::dataset;

/// Voxel IoU against the world's exact traversability, where it has one (and
/// the last network call per cell of the configured scans as the single-frame row).
pub fn voxel_table(map: &Map, cfg: &RawConfig, layers: &[&str]) -> Result<Option<VoxelEvaluation>> {
    let Some(world) = dataset::world_truth(cfg)? else { return Ok(None) };
    let source = dataset::open(cfg)?;
    let scans = (0..source.len()).into_par_iter().map(|i| source.scan(i)).collect::<Result<Vec<_>, _>>()?;
    let truth = cell_truth(&world.surface_samples(map.geometry().resolution() / 2.0), map);
    Ok(Some(eval_voxels(map, layers, &truth, &last_network_call(&scans, map))?))
}

/// Which protocol was used, and the table.
pub fn traversability_table(
    map: &Map,
    cfg: &RawConfig,
    layers: &[&str],
) -> Result<(&'static str, TraversabilityTable)> {
    if let Some(world) = dataset::world_truth(cfg)? {
        let frames =
            (0..world.truth_frames()).into_par_iter().map(|i| world.truth_frame(i)).collect::<Result<Vec<_>, _>>()?;
        return Ok(("reprojection", eval_reprojection(map, layers, &frames)?));
    }
    let source = dataset::open(cfg)?;
    let set = dataset::label_set(cfg)?.ok_or_else(|| anyhow!("traversability evaluation needs a `label_set`"))?;
    let table = eval_traversability_points(map, layers, source.len(), |i| {
        let scan = source.scan(i)?;
        let gt = source.ground_truth(i)?.ok_or_else(|| anyhow!("scan {i} has no ground truth"))?;
        let truth = gt.iter().map(|&c| dataset::traversability_of_class(&set, c).map(|t| t == 1)).collect();
        Ok((scan, truth))
    })?;
    Ok(("points", table))
}
