//! Point-query evaluation (the S-BKI protocol): look up the cell of every
//! ground-truth point; the map predicts the cell's class if it is OCCUPIED,
//! else 0. Points with ground-truth class 0 are ignored; IoU per class from
//! the pooled confusion, mIoU over the classes present in the ground truth;
//! the input labels are scored on the same points.
//!
//! Two protocols: *final* queries every scan's points in the map of all scans;
//! *online* queries scan i's points right after scan i is inserted (what a
//! robot sees while it drives), pooled over the sequence and as the mean of
//! the per-scan mIoUs. Both come from one mapping pass.

use anyhow::{anyhow, bail, Result};
use mlmap_core::{CellState, Layer, LayerGrid, Map, Scan};
use mlmap_datasets::ScanSource;
use rayon::prelude::*;
use serde::Serialize;

pub use super::confusion::Confusion;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Protocol {
    Final,
    Online,
    Both,
}

impl Protocol {
    fn has_final(self) -> bool {
        self != Protocol::Online
    }

    fn has_online(self) -> bool {
        self != Protocol::Final
    }

    /// How often [`map_and_eval_points`] reads each scan: to map (and score
    /// online), then again for the final protocol.
    pub fn passes(self) -> u64 {
        if self.has_final() {
            2
        } else {
            1
        }
    }
}

/// Which points count, and the second class mean.
#[derive(Clone, Copy, Debug, Default)]
pub struct PointOptions {
    /// Only points within this distance (m) of their own scan's origin.
    pub max_range: Option<f64>,
    /// A second mIoU over the classes with at least this many points.
    pub min_points: Option<u64>,
}

/// Scores from one confusion matrix.
#[derive(Clone, Debug, Serialize)]
pub struct Scores {
    pub miou: f64,
    pub accuracy: f64,
    /// Over the classes with at least `min_points` ground-truth points.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub miou_min_points: Option<f64>,
    /// `confusion[gt][pred]`, point counts; row 0 (unlabelled) is empty.
    pub confusion: Vec<Vec<u64>>,
}

impl Scores {
    fn of(c: &Confusion, opts: &PointOptions) -> Self {
        Scores {
            miou: c.miou(),
            accuracy: c.accuracy(),
            miou_min_points: opts.min_points.map(|n| c.miou_over(n)),
            confusion: c.rows(),
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct OnlineScores {
    #[serde(flatten)]
    pub pooled: Scores,
    /// The mean over scans of each scan's own mIoU (its present classes).
    pub mean_scan_miou: f64,
    pub scans: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct ClassScore {
    pub class: u32,
    pub name: String,
    pub gt_points: u64,
    pub input_iou: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub final_iou: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub online_iou: Option<f64>,
}

#[derive(Clone, Debug, Serialize)]
pub struct PointEvaluation {
    pub protocol: Protocol,
    pub points: u64,
    pub classes_present: usize,
    pub max_range: Option<f64>,
    pub min_points: Option<u64>,
    /// The input labels (single-scan segmentation) on the same points.
    pub input: Scores,
    #[serde(rename = "final", skip_serializing_if = "Option::is_none")]
    pub final_map: Option<Scores>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub online: Option<OnlineScores>,
    pub per_class: Vec<ClassScore>,
}

impl PointEvaluation {
    /// The human-readable form.
    pub fn table(&self) -> String {
        let e = self;
        let line = |name: &str, s: &Scores| {
            let extra =
                s.miou_min_points.map(|m| format!("  (classes with ≥ {} points: {m:.2})", e.min_points.unwrap_or(0)));
            format!("{name:<7} mIoU {:6.2}  accuracy {:6.2}{}\n", s.miou, s.accuracy, extra.unwrap_or_default())
        };
        let range = e.max_range.map(|r| format!(" within {r} m of their scan's origin")).unwrap_or_default();
        let mut t = format!("{} points{range}, {} classes present\n", e.points, e.classes_present);
        t.push_str(&line("input", &e.input));
        if let Some(f) = &e.final_map {
            t.push_str(&line("final", f));
        }
        if let Some(o) = &e.online {
            t.push_str(&line("online", &o.pooled));
            t.push_str(&format!("online mean of {} per-scan mIoUs {:.2}\n", o.scans, o.mean_scan_miou));
        }
        t.push_str("class                 points   input   final  online\n");
        let cell = |v: Option<f64>| v.map(|v| format!("{v:6.2}")).unwrap_or_else(|| format!("{:>6}", "-"));
        for c in &e.per_class {
            t.push_str(&format!(
                "{:>3} {:<14} {:>10}  {:6.2}  {}  {}\n",
                c.class,
                c.name,
                c.gt_points,
                c.input_iou,
                cell(c.final_iou),
                cell(c.online_iou)
            ));
        }
        t
    }
}

/// Scores `layer` of a map of all scans of `source` (the final protocol);
/// classes are named by the layer.
pub fn eval_points(map: &Map, layer: &str, source: &dyn ScanSource, opts: &PointOptions) -> Result<PointEvaluation> {
    eval_points_with(map, layer, source.len(), opts, |i| source_frame(source, i))
}

/// As [`eval_points`], with scans and their ground truth from `frame(i)`, `i < n`.
pub fn eval_points_with(
    map: &Map,
    layer: &str,
    n: usize,
    opts: &PointOptions,
    frame: impl Fn(usize) -> Result<(Scan, Vec<u32>)>,
) -> Result<PointEvaluation> {
    let (input, mapped) = final_confusions(map, layer, n, opts, frame)?;
    Ok(evaluation(Protocol::Final, &class_names(map, layer)?, opts, input, Some(mapped), None))
}

/// The input and map confusions of all scans' points in `map`.
fn final_confusions(
    map: &Map,
    layer: &str,
    n: usize,
    opts: &PointOptions,
    frame: impl Fn(usize) -> Result<(Scan, Vec<u32>)>,
) -> Result<(Confusion, Confusion)> {
    let (l, grid) = class_layer(map, layer)?;
    let (mut input, mut mapped) = (Confusion::new(l.channels()), Confusion::new(l.channels()));
    for i in 0..n {
        let (scan, gt) = frame(i)?;
        let (ci, cm) = score_scan(map, l, grid, &scan, &gt, opts, i)?;
        input = input.merge(&ci);
        mapped = mapped.merge(&cm);
    }
    Ok((input, mapped))
}

/// Inserts the scans `frame(0..n)` into `map` and scores `layer` by
/// `protocol`: online right after each insertion, final once all are in.
pub fn map_and_eval_points(
    map: &mut Map,
    layer: &str,
    n: usize,
    opts: &PointOptions,
    protocol: Protocol,
    frame: impl Fn(usize) -> Result<(Scan, Vec<u32>)>,
) -> Result<PointEvaluation> {
    let k = class_layer(map, layer)?.0.channels();
    let mut input = Confusion::new(k);
    let mut online = Confusion::new(k);
    let mut scan_mious = Vec::with_capacity(n);
    for i in 0..n {
        let (scan, gt) = frame(i)?;
        map.insert(&scan).map_err(|e| anyhow!("scan {i}: {e}"))?;
        if protocol.has_online() {
            let (l, grid) = class_layer(map, layer)?;
            let (ci, co) = score_scan(map, l, grid, &scan, &gt, opts, i)?;
            if co.total() > 0 {
                scan_mious.push(co.miou());
            }
            input = input.merge(&ci);
            online = online.merge(&co);
        }
    }
    // The final pass scores the same points, so its input confusion is the online pass's.
    let final_map = if protocol.has_final() {
        let (final_input, final_map) = final_confusions(map, layer, n, opts, frame)?;
        input = final_input;
        Some(final_map)
    } else {
        None
    };
    let online = protocol.has_online().then_some((online, scan_mious.as_slice()));
    Ok(evaluation(protocol, &class_names(map, layer)?, opts, input, final_map, online))
}

fn source_frame(source: &dyn ScanSource, i: usize) -> Result<(Scan, Vec<u32>)> {
    let scan = source.scan(i)?;
    let gt = source.ground_truth(i)?.ok_or_else(|| anyhow!("scan {i} of {} has no ground truth", source.describe()))?;
    Ok((scan, gt))
}

/// Scores of the scans of `source` by `protocol`, mapping them into `map`;
/// `progress` is called after each scan is read (`protocol.passes()` times per scan).
pub fn map_and_eval_source(
    map: &mut Map,
    layer: &str,
    source: &dyn ScanSource,
    opts: &PointOptions,
    protocol: Protocol,
    progress: impl Fn(),
) -> Result<PointEvaluation> {
    let frame = |i| {
        let f = source_frame(source, i);
        progress();
        f
    };
    map_and_eval_points(map, layer, source.len(), opts, protocol, frame)
}

fn class_layer<'m>(map: &'m Map, layer: &str) -> Result<(&'m dyn Layer, &'m LayerGrid)> {
    let (l, grid) = map.layer(layer).ok_or_else(|| anyhow!("the map has no layer `{layer}`"))?;
    if !l.cell_kind().is_categorical() {
        bail!("layer `{layer}` is a {} layer; point evaluation needs a layer of classes", l.kind());
    }
    Ok((l, grid))
}

fn class_names(map: &Map, layer: &str) -> Result<Vec<String>> {
    Ok(class_layer(map, layer)?.0.class_names())
}

/// The input and map confusions of scan `i`'s points.
fn score_scan(
    map: &Map,
    l: &dyn Layer,
    grid: &LayerGrid,
    scan: &Scan,
    gt: &[u32],
    opts: &PointOptions,
    i: usize,
) -> Result<(Confusion, Confusion)> {
    let k = l.channels();
    let labels = scan.labels.as_ref().ok_or_else(|| anyhow!("scan {i} has no input labels"))?;
    if gt.len() != scan.len() || labels.len() != scan.len() {
        bail!("scan {i}: {} points, {} input labels, {} ground-truth labels", scan.len(), labels.len(), gt.len());
    }
    let geo = map.geometry();
    let points = scan.map_points();
    let max_range2 = opts.max_range.map(|r| r * r);
    let within = |p: [f32; 3]| {
        max_range2.is_none_or(|r2| (0..3).map(|a| (p[a] as f64 - scan.origin[a]).powi(2)).sum::<f64>() <= r2)
    };
    let pred = |p: [f32; 3]| {
        geo.cell_of_f32(p)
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
            .unwrap_or(0)
    };
    Ok((0..points.len())
        .into_par_iter()
        .fold(
            || (Confusion::new(k), Confusion::new(k)),
            |(mut ci, mut cm), j| {
                let g = gt[j];
                if g != 0 && (g as usize) < k && within(points[j]) {
                    ci.add(g, labels[j]);
                    cm.add(g, pred(points[j]));
                }
                (ci, cm)
            },
        )
        .reduce(|| (Confusion::new(k), Confusion::new(k)), |(a1, b1), (a2, b2)| (a1.merge(&a2), b1.merge(&b2))))
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

fn evaluation(
    protocol: Protocol,
    names: &[String],
    opts: &PointOptions,
    input: Confusion,
    final_map: Option<Confusion>,
    online: Option<(Confusion, &[f64])>,
) -> PointEvaluation {
    let k = input.classes();
    let per_class = (1..k)
        .filter(|&c| input.gt_count(c) > 0)
        .map(|c| ClassScore {
            class: c as u32,
            name: names.get(c).cloned().unwrap_or_default(),
            gt_points: input.gt_count(c),
            input_iou: input.iou(c),
            final_iou: final_map.as_ref().map(|m| m.iou(c)),
            online_iou: online.as_ref().map(|(o, _)| o.iou(c)),
        })
        .collect::<Vec<_>>();
    PointEvaluation {
        protocol,
        points: input.total(),
        classes_present: per_class.len(),
        max_range: opts.max_range,
        min_points: opts.min_points,
        input: Scores::of(&input, opts),
        final_map: final_map.as_ref().map(|m| Scores::of(m, opts)),
        online: online.map(|(o, scan_mious)| OnlineScores {
            pooled: Scores::of(&o, opts),
            mean_scan_miou: mean(scan_mious),
            scans: scan_mious.len(),
        }),
        per_class,
    }
}
