//! Voxel IoU against a ground-truth grid (a world's exact traversability,
//! majority per cell), posterior variance, and the error of a
//! Gaussian layer against the true field.

use mlmap_core::TRAVERSABILITY;
use std::collections::HashMap;

use anyhow::{anyhow, Result};
use mlmap_core::{CellIndex, Map, Scan};
use serde::Serialize;

use mlmap_datasets::SurfaceSample;

use super::binary::{BinaryIou, IouRow};

/// Ground truth per cell: counts of traversable / untraversable samples and the field.
#[derive(Clone, Copy, Debug, Default)]
pub struct CellTruth {
    pub traversable: u32,
    pub untraversable: u32,
    pub field_sum: f64,
    pub field_n: u32,
}

/// Exact traversability and the true field per map cell, from dense surface samples.
pub fn cell_truth(samples: &[SurfaceSample], map: &Map) -> HashMap<CellIndex, CellTruth> {
    let geo = map.geometry();
    let mut truth: HashMap<CellIndex, CellTruth> = HashMap::new();
    for t in samples {
        let Ok(c) = geo.cell_of_f32(t.point) else { continue };
        let e = truth.entry(c).or_default();
        if t.traversable {
            e.traversable += 1;
        } else {
            e.untraversable += 1;
        }
        if t.field.is_finite() {
            e.field_sum += t.field as f64;
            e.field_n += 1;
        }
    }
    truth
}

/// The memoryless baseline of the voxel table: each cell keeps the network's
/// last call (the scans' `traversability`, in order).
pub fn last_network_call<'a>(scans: impl IntoIterator<Item = &'a Scan>, map: &Map) -> HashMap<CellIndex, bool> {
    let geo = map.geometry();
    let mut calls = HashMap::new();
    for scan in scans {
        let Some(t) = scan.field(TRAVERSABILITY) else { continue };
        for (p, &v) in scan.map_points().iter().zip(t) {
            if let (Ok(c), true) = (geo.cell_of_f32(*p), v.is_finite()) {
                calls.insert(c, v > 0.5);
            }
        }
    }
    calls
}

#[derive(Clone, Debug, Serialize)]
pub struct VoxelEvaluation {
    pub segmentation: IouRow,
    pub layers: Vec<(String, IouRow)>,
    pub cells: u64,
}

/// Voxel IoU on the cells where the truth, the single-frame estimate
/// (`segmentation`: the last network call per cell) and every layer have a value.
pub fn eval_voxels(
    map: &Map,
    names: &[&str],
    truth: &HashMap<CellIndex, CellTruth>,
    segmentation: &HashMap<CellIndex, bool>,
) -> Result<VoxelEvaluation> {
    let layers = names
        .iter()
        .map(|n| map.layer(n).ok_or_else(|| anyhow!("the map has no layer `{n}`")))
        .collect::<Result<Vec<_>>>()?;
    let mut t = vec![BinaryIou::default(); names.len() + 1];
    let mut keys: Vec<&CellIndex> = truth.keys().collect();
    keys.sort_unstable();
    'cells: for c in keys {
        let ct = truth[c];
        if ct.traversable == ct.untraversable {
            continue;
        }
        let Some(&seg) = segmentation.get(c) else { continue };
        let (block, local) = map.geometry().locate(*c);
        let mut calls = Vec::with_capacity(layers.len());
        for (l, g) in &layers {
            let stats = g.cell(block.key(), local);
            let stats = stats.as_deref();
            match l.value(stats).p {
                Some(p) if l.state(stats).is_known() => calls.push(p > 0.5),
                _ => continue 'cells,
            }
        }
        let gt = ct.traversable > ct.untraversable;
        t[0].add(gt, seg);
        for (j, call) in calls.into_iter().enumerate() {
            t[j + 1].add(gt, call);
        }
    }
    Ok(VoxelEvaluation {
        segmentation: t[0].row(),
        layers: names.iter().zip(&t[1..]).map(|(n, r)| (n.to_string(), r.row())).collect(),
        cells: t[0].total(),
    })
}

/// Mean posterior variance of each layer over the cells known in all of them.
pub fn mean_variance(map: &Map, names: &[&str]) -> Result<Vec<f64>> {
    let layers = names
        .iter()
        .map(|n| map.layer(n).ok_or_else(|| anyhow!("the map has no layer `{n}`")))
        .collect::<Result<Vec<_>>>()?;
    let (first, grid) = layers[0];
    let mut sums = vec![0.0f64; layers.len()];
    let mut n = 0u64;
    for (key, data) in grid.iter() {
        for (i, stats) in data.cells().enumerate() {
            if !first.state(Some(&stats)).is_known() {
                continue;
            }
            let vars: Option<Vec<f32>> = layers
                .iter()
                .map(|(l, g)| {
                    let s = g.cell(key, i);
                    let s = s.as_deref();
                    if l.state(s).is_known() {
                        l.value(s).variance
                    } else {
                        None
                    }
                })
                .collect();
            if let Some(v) = vars {
                for (s, x) in sums.iter_mut().zip(v) {
                    *s += x as f64;
                }
                n += 1;
            }
        }
    }
    Ok(sums.into_iter().map(|s| if n == 0 { 0.0 } else { s / n as f64 }).collect())
}
