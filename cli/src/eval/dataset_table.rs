//! The traversability table for a configured dataset: image reprojection on
//! the synthetic world's camera frames, the point-query rule on LiDAR
//! datasets with ground-truth labels (truth: the label set's traversable
//! classes; unlabelled points ignored).

use anyhow::{anyhow, Result};
use mlmap_core::Map;
use mlmap_sim::CameraFrame;
use rayon::prelude::*;

use super::reprojection::{eval_reprojection, eval_traversability_points, TraversabilityTable};
use super::voxel::{cell_truth, eval_voxels, last_network_call, VoxelEvaluation};
use mlmap::config::RawConfig;
use mlmap::dataset;

/// Voxel IoU on the synthetic world against its exact traversability (and the
/// last network call per cell as the single-frame row).
pub fn synthetic_voxel_table(map: &Map, cfg: &RawConfig, layers: &[&str]) -> Result<Option<VoxelEvaluation>> {
    if dataset::format(cfg)? != "synthetic" {
        return Ok(None);
    }
    let world = dataset::synthetic_world(cfg)?;
    let frames: Vec<_> = (0..world.len()).into_par_iter().map(|i| world.lidar(i)).collect();
    let truth = cell_truth(&world.surface_samples(map.geometry().resolution() / 2.0), map);
    Ok(Some(eval_voxels(map, layers, &truth, &last_network_call(frames.iter().map(|f| &f.scan), map))?))
}

/// Which protocol was used, and the table.
pub fn traversability_table(
    map: &Map,
    cfg: &RawConfig,
    layers: &[&str],
) -> Result<(&'static str, TraversabilityTable)> {
    if dataset::format(cfg)? == "synthetic" {
        let world = dataset::synthetic_world(cfg)?;
        let cameras: Vec<CameraFrame> = (0..world.len()).into_par_iter().map(|i| world.camera(i)).collect();
        return Ok(("reprojection", eval_reprojection(map, layers, &cameras)?));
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
