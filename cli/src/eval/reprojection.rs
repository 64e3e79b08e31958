//! Traversability IoU of single-frame segmentation versus map layers, on the
//! same samples for every row: the paper's image reprojection (every pixel
//! with depth is back-projected and its map cell queried, P(traversable) >
//! 0.5), or the same rule on the points of a LiDAR dataset. A sample counts
//! when it has ground truth, a network prediction and a value in every
//! evaluated layer.

use anyhow::{anyhow, Result};
use mlmap_core::TRAVERSABILITY;
use mlmap_core::{Map, Scan};
use mlmap_datasets::TruthFrame;
use rayon::prelude::*;
use serde::Serialize;

use super::binary::{BinaryIou, IouRow};

/// The paper's table: segmentation and one row per map layer.
#[derive(Clone, Debug, Serialize)]
pub struct TraversabilityTable {
    pub segmentation: IouRow,
    /// Layer name → row.
    pub layers: Vec<(String, IouRow)>,
    pub samples: u64,
}

struct Judge<'a> {
    map: &'a Map,
    layers: Vec<(&'a dyn mlmap_core::Layer, &'a mlmap_core::LayerGrid)>,
}

impl<'a> Judge<'a> {
    fn new(map: &'a Map, names: &[&str]) -> Result<Self> {
        let layers = names
            .iter()
            .map(|n| map.layer(n).ok_or_else(|| anyhow!("the map has no layer `{n}`")))
            .collect::<Result<Vec<_>>>()?;
        Ok(Judge { map, layers })
    }

    /// Each layer's traversable / untraversable call at `p`, if all have one.
    fn predict(&self, p: [f32; 3], out: &mut Vec<bool>) -> bool {
        out.clear();
        let geo = self.map.geometry();
        let Ok(cell) = geo.cell_of_f32(p) else { return false };
        let (block, local) = geo.locate(cell);
        for (l, g) in &self.layers {
            match l.value(g.cell(block.key(), local).as_deref()).p {
                Some(v) if l.state(g.cell(block.key(), local).as_deref()).is_known() => out.push(v > 0.5),
                _ => return false,
            }
        }
        true
    }

    fn table(&self, tallies: Vec<BinaryIou>, names: &[&str]) -> TraversabilityTable {
        TraversabilityTable {
            segmentation: tallies[0].row(),
            layers: names.iter().zip(&tallies[1..]).map(|(n, t)| (n.to_string(), t.row())).collect(),
            samples: tallies[0].total(),
        }
    }
}

fn merge(a: Vec<BinaryIou>, b: Vec<BinaryIou>) -> Vec<BinaryIou> {
    a.iter().zip(&b).map(|(x, y)| x.merge(y)).collect()
}

/// Reprojection of camera frames: every pixel with depth, a true traversability
/// and a segmentation call (`frame.traversability`, `segmentation`: > 0.5 is traversable).
pub fn eval_reprojection(map: &Map, names: &[&str], frames: &[TruthFrame]) -> Result<TraversabilityTable> {
    let judge = Judge::new(map, names)?;
    let k = names.len() + 1;
    let tallies = frames
        .par_iter()
        .map(|TruthFrame { frame: f, segmentation }| -> Result<Vec<BinaryIou>> {
            let truth = f
                .traversability
                .as_deref()
                .ok_or_else(|| anyhow!("{}: reprojection needs the true traversability", f.image_path.display()))?;
            let mut t = vec![BinaryIou::default(); k];
            let mut calls = Vec::new();
            for v in 0..f.height {
                for u in 0..f.width {
                    let i = v * f.width + u;
                    let (d, gt, seg) = (f.depth[i] as f64, truth[i], segmentation[i]);
                    if d <= 0.0 || gt.is_nan() || seg.is_nan() {
                        continue;
                    }
                    let ray = [(u as f64 - f.cx) * d / f.fx, (v as f64 - f.cy) * d / f.fy, d];
                    let w = f.camera_to_world.apply(ray);
                    if !judge.predict([w[0] as f32, w[1] as f32, w[2] as f32], &mut calls) {
                        continue;
                    }
                    t[0].add(gt > 0.5, seg > 0.5);
                    for (j, &c) in calls.iter().enumerate() {
                        t[j + 1].add(gt > 0.5, c);
                    }
                }
            }
            Ok(t)
        })
        .try_reduce(|| vec![BinaryIou::default(); k], |a, b| Ok(merge(a, b)))?;
    Ok(judge.table(tallies, names))
}

/// The same rule on LiDAR points: the network's call is the scan's `traversability` channel
/// (> 0.5), the truth `truth[i]` (`None`: unlabelled, skipped).
pub fn eval_traversability_points(
    map: &Map,
    names: &[&str],
    n: usize,
    frame: impl Fn(usize) -> Result<(Scan, Vec<Option<bool>>)>,
) -> Result<TraversabilityTable> {
    let judge = Judge::new(map, names)?;
    let k = names.len() + 1;
    let mut total = vec![BinaryIou::default(); k];
    for i in 0..n {
        let (scan, truth) = frame(i)?;
        let seg = scan.field(TRAVERSABILITY).ok_or_else(|| anyhow!("scan {i} has no traversability channel"))?;
        let points = scan.map_points();
        let t = (0..points.len())
            .into_par_iter()
            .fold(
                || (vec![BinaryIou::default(); k], Vec::new()),
                |(mut t, mut calls), j| {
                    if let (Some(gt), true) = (truth[j], seg[j].is_finite()) {
                        if judge.predict(points[j], &mut calls) {
                            t[0].add(gt, seg[j] > 0.5);
                            for (c, &call) in calls.iter().enumerate() {
                                t[c + 1].add(gt, call);
                            }
                        }
                    }
                    (t, calls)
                },
            )
            .map(|(t, _)| t)
            .reduce(|| vec![BinaryIou::default(); k], merge);
        total = merge(total, t);
    }
    Ok(judge.table(total, names))
}
