//! Point-query evaluation (the S-BKI protocol): map all scans, then look up
//! the cell of every ground-truth point; the map predicts the cell's class if
//! it is OCCUPIED, else 0. Points with ground-truth class 0 are ignored; IoU
//! per class from the pooled confusion, mIoU over the classes present in the
//! ground truth; the input labels are scored on the same points.

use anyhow::{anyhow, bail, Result};
use mlmap_core::{CellState, Map};
use mlmap_datasets::ScanSource;
use rayon::prelude::*;
use serde::Serialize;

/// A pooled confusion matrix `counts[gt][pred]` over `k` classes.
#[derive(Clone, Debug)]
pub struct Confusion {
    k: usize,
    counts: Vec<u64>,
}

impl Confusion {
    pub fn new(k: usize) -> Self {
        Confusion { k, counts: vec![0; k * k] }
    }

    pub fn add(&mut self, gt: u32, pred: u32) {
        let (g, p) = (gt as usize, (pred as usize).min(self.k - 1));
        if g < self.k {
            self.counts[g * self.k + p] += 1;
        }
    }

    pub fn merge(mut self, o: &Confusion) -> Self {
        for (a, b) in self.counts.iter_mut().zip(&o.counts) {
            *a += b;
        }
        self
    }

    fn at(&self, g: usize, p: usize) -> u64 {
        self.counts[g * self.k + p]
    }

    pub fn gt_count(&self, c: usize) -> u64 {
        (0..self.k).map(|p| self.at(c, p)).sum()
    }

    /// IoU of class `c` in percent; ground-truth class 0 is not scored.
    pub fn iou(&self, c: usize) -> f64 {
        let tp = self.at(c, c);
        let fnn = self.gt_count(c) - tp;
        let fp: u64 = (1..self.k).filter(|&g| g != c).map(|g| self.at(g, c)).sum();
        let d = tp + fp + fnn;
        if d == 0 {
            0.0
        } else {
            100.0 * tp as f64 / d as f64
        }
    }

    /// Mean IoU over the classes `1..k` present in the ground truth.
    pub fn miou(&self) -> f64 {
        let present: Vec<usize> = (1..self.k).filter(|&c| self.gt_count(c) > 0).collect();
        if present.is_empty() {
            return 0.0;
        }
        present.iter().map(|&c| self.iou(c)).sum::<f64>() / present.len() as f64
    }

    pub fn accuracy(&self) -> f64 {
        let total: u64 = (1..self.k).map(|c| self.gt_count(c)).sum();
        let right: u64 = (1..self.k).map(|c| self.at(c, c)).sum();
        if total == 0 {
            0.0
        } else {
            100.0 * right as f64 / total as f64
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct ClassScore {
    pub class: u32,
    pub name: String,
    pub gt_points: u64,
    pub input_iou: f64,
    pub map_iou: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct PointEvaluation {
    pub points: u64,
    pub classes_present: usize,
    pub input_miou: f64,
    pub map_miou: f64,
    pub input_accuracy: f64,
    pub map_accuracy: f64,
    pub per_class: Vec<ClassScore>,
}

/// Scores `layer` of `map` against the ground truth of every scan of `source`.
pub fn eval_points(map: &Map, layer: &str, source: &dyn ScanSource, names: &[String]) -> Result<PointEvaluation> {
    eval_points_with(map, layer, source.len(), names, |i| {
        let scan = source.scan(i)?;
        let gt = source.ground_truth(i)?.ok_or_else(|| anyhow!("scan {i} has no ground truth"))?;
        Ok((scan, gt))
    })
}

/// As [`eval_points`], with scans and their ground truth from `frame(i)`, `i < n`.
pub fn eval_points_with(
    map: &Map,
    layer: &str,
    n: usize,
    names: &[String],
    frame: impl Fn(usize) -> Result<(mlmap_core::Scan, Vec<u32>)>,
) -> Result<PointEvaluation> {
    let (l, grid) = map.layer(layer).ok_or_else(|| anyhow!("the map has no layer `{layer}`"))?;
    if !l.cell_kind().is_categorical() {
        bail!("layer `{layer}` is a {} layer; point evaluation needs a layer of classes", l.kind());
    }
    let k = l.channels();
    let geo = map.geometry();
    let mut input = Confusion::new(k);
    let mut mapped = Confusion::new(k);
    for i in 0..n {
        let (scan, gt) = frame(i)?;
        let labels = scan.labels.as_ref().ok_or_else(|| anyhow!("scan {i} has no input labels"))?;
        let points = scan.map_points();
        let (ci, cm) = (0..points.len())
            .into_par_iter()
            .fold(
                || (Confusion::new(k), Confusion::new(k)),
                |(mut ci, mut cm), j| {
                    let g = gt[j];
                    if g == 0 || g as usize >= k {
                        return (ci, cm);
                    }
                    ci.add(g, labels[j]);
                    let pred = geo
                        .cell_of_f32(points[j])
                        .ok()
                        .map(|c| {
                            let (b, li) = geo.locate(c);
                            let v = l.value(grid.cell(b.key(), li).as_deref());
                            if v.state == CellState::Occupied {
                                v.class.unwrap_or(0)
                            } else {
                                0
                            }
                        })
                        .unwrap_or(0);
                    cm.add(g, pred);
                    (ci, cm)
                },
            )
            .reduce(|| (Confusion::new(k), Confusion::new(k)), |(a1, b1), (a2, b2)| (a1.merge(&a2), b1.merge(&b2)));
        input = input.merge(&ci);
        mapped = mapped.merge(&cm);
    }
    let per_class = (1..k)
        .filter(|&c| input.gt_count(c) > 0)
        .map(|c| ClassScore {
            class: c as u32,
            name: names.get(c).cloned().unwrap_or_default(),
            gt_points: input.gt_count(c),
            input_iou: input.iou(c),
            map_iou: mapped.iou(c),
        })
        .collect::<Vec<_>>();
    Ok(PointEvaluation {
        points: (1..k).map(|c| input.gt_count(c)).sum(),
        classes_present: per_class.len(),
        input_miou: input.miou(),
        map_miou: mapped.miou(),
        input_accuracy: input.accuracy(),
        map_accuracy: mapped.accuracy(),
        per_class,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iou_counts_zero_predictions_as_misses_and_ignores_gt_zero() {
        let mut c = Confusion::new(3);
        c.add(1, 1);
        c.add(1, 0);
        c.add(2, 1);
        c.add(2, 2);
        assert!((c.iou(1) - 100.0 / 3.0).abs() < 1e-9); // tp 1, fn 1, fp 1
        assert!((c.iou(2) - 50.0).abs() < 1e-9);
        assert!((c.miou() - (100.0 / 3.0 + 50.0) / 2.0).abs() < 1e-9);
        assert_eq!(c.accuracy(), 50.0);
    }
}
