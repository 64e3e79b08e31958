//! One scan's traversability evidence.
//!
//! `exact`: the training points are the in-range hits; every source adds one
//! (soft) measurement per point, the semantic and Gaussian ones read at the
//! point's cell after this scan's update of those layers.
//! `la3dm`: the original sequence — pseudo-labels drawn for every raw point in
//! an OCCUPIED semantic cell, voxel-downsampled by majority, one Beta update;
//! then the network labels (majority per voxel, no range limit, no free
//! samples), a second Beta update.

use crate::normal::probability_in_interval;
use mlmap_core::par::flat_map_ranges;
use mlmap_core::rng::stream_id;
use mlmap_core::voxel::{downsample, PointCloud};
use mlmap_core::{CellState, Compat, Folds, LayerView, Posterior, Result, Support, UpdateContext, TRAVERSABILITY};
use rayon::prelude::*;

use crate::params::{Coupling, Source};
use crate::pseudo::{beta_mode, measurement, semantic_beta};

/// Probability of "traversable" that a posterior-reading source gives from a
/// cell's statistics in `view`'s layer, if the cell is usable, and the
/// source's certainty of it where its coupling weighs by that
/// ([`Coupling::Confidence`]; 1 otherwise).
fn source_probability(source: &Source, view: &LayerView, stats: &[f32]) -> Option<(f32, f32)> {
    let weighs = matches!(source.coupling(), Coupling::Confidence { .. });
    match (source, view.layer.posterior(stats)) {
        (Source::Semantic { traversable, untraversable, .. }, Posterior::Categorical { evidence, prior }) => {
            // Only cells the semantic layer calls OCCUPIED carry class information.
            if view.layer.state(Some(stats)) != CellState::Occupied {
                return None;
            }
            let (a, b) = semantic_beta(evidence, prior, traversable, untraversable);
            let certainty = if weighs { a.max(b) / evidence.iter().map(|e| e + prior).sum::<f32>() } else { 1.0 };
            Some((beta_mode(a, b), certainty))
        }
        (Source::Gaussian { low, high, .. }, Posterior::Gaussian { mean, variance }) => {
            if !view.layer.state(Some(stats)).is_known() {
                return None;
            }
            let p = probability_in_interval(mean, variance, *low, *high);
            Some((p, if weighs { p.max(1.0 - p) } else { 1.0 }))
        }
        _ => None,
    }
}

/// Per source, the view of the layer it reads, where that layer took this
/// scan (a layer that did not has no evidence of it to pass on).
fn fresh_readers<'c, 'a>(ctx: &'c UpdateContext<'a>, sources: &[Source]) -> Vec<Option<&'c LayerView<'a>>> {
    let mut views = ctx.inputs.iter().zip(&ctx.fresh);
    sources
        .iter()
        .map(|s| match s {
            Source::Network => None,
            _ => views.next().and_then(|(v, &fresh)| fresh.then_some(v)),
        })
        .collect()
}

/// Hits per run that share block readers (in voxel order, neighbours mostly share blocks).
const READ_CHUNK: usize = 512;

/// Asks for `(positions, traversable measurements, measurement counts)` to be folded.
fn fold_measurements(folds: &mut Folds, support: Support, positions: Vec<[f32; 3]>, y: &[f32], n: &[f32]) {
    folds.add(support, positions, |i| [(0, y[i]), (1, n[i] - y[i])]);
}

pub fn fold_exact(ctx: &UpdateContext, folds: &mut Folds, name: &str, sources: &[Source]) -> Result<()> {
    let scan = ctx.scan;
    let network = scan.hits.fields.get(TRAVERSABILITY).map(Vec::as_slice);
    let hits: Vec<usize> = scan.in_range_hits().collect();
    let readers = fresh_readers(ctx, sources);
    let base = stream_id(name);
    let readers = &readers;
    let measured: Vec<([f32; 3], f32, f32)> = flat_map_ranges(hits.len(), READ_CHUNK, |run, out| {
        // One reader per source over this run of neighbouring hits.
        let mut near: Vec<_> = readers.iter().map(|v| v.map(|v| v.reader())).collect();
        out.extend(hits[run].iter().filter_map(|&i| {
            let p = scan.hits.positions[i];
            let (mut y, mut n) = (0.0f32, 0.0f32);
            for (s, ((source, view), reader)) in sources.iter().zip(readers).zip(&mut near).enumerate() {
                let prob = match (source, view, reader) {
                    (Source::Network, _, _) => network.map(|t| (t[i], 1.0)).filter(|v| v.0.is_finite()),
                    (_, Some(v), Some(r)) => r.stats_at(p).and_then(|stats| source_probability(source, v, &stats)),
                    _ => None,
                };
                if let Some((prob, certainty)) = prob {
                    let coupling = source.coupling();
                    let sample = coupling == Coupling::Sample && !matches!(source, Source::Network);
                    let w = coupling.weight(certainty);
                    if w > 0.0 {
                        y += w * measurement(prob, sample, ctx.seed, base ^ s as u64, scan.sequence, i as u64);
                        n += w;
                    }
                }
            }
            (n > 0.0).then_some((p, y, n))
        }));
    });
    let (mut positions, mut ys, mut ns) = (Vec::new(), Vec::new(), Vec::new());
    for (p, y, n) in measured {
        positions.push(p);
        ys.push(y);
        ns.push(n);
    }
    fold_measurements(folds, Support::Exact, positions, &ys, &ns);
    Ok(())
}

/// Majority of 0/1 labels per voxel (ties to 0, the smaller id) from their mean.
fn binarize(mean: f32) -> f32 {
    if mean > 0.5 {
        1.0
    } else {
        0.0
    }
}

pub fn fold_la3dm(ctx: &UpdateContext, folds: &mut Folds, name: &str, sources: &[Source]) -> Result<()> {
    let scan = ctx.scan;
    let readers = fresh_readers(ctx, sources);
    for (s, (source, reader)) in sources.iter().zip(&readers).enumerate() {
        match source {
            Source::Network => {
                let Some(t) = scan.hits.fields.get(TRAVERSABILITY).map(Vec::as_slice) else { continue };
                let (positions, y): (Vec<[f32; 3]>, Vec<f32>) = scan
                    .hits
                    .positions
                    .iter()
                    .zip(t)
                    .filter(|(_, v)| v.is_finite())
                    .map(|(p, &v)| (*p, binarize(v)))
                    .unzip();
                let n = vec![1.0; y.len()];
                fold_measurements(folds, Support::La3dm, positions, &y, &n);
            }
            _ => {
                let Some(view) = *reader else { continue };
                let stream = stream_id(name) ^ s as u64;
                let drawn: Vec<Option<([f32; 3], f32)>> = scan
                    .raw_positions
                    .par_iter()
                    .enumerate()
                    .map(|(j, &p)| {
                        view.stats_at(p).and_then(|stats| source_probability(source, view, &stats)).map(|(prob, _)| {
                            (
                                p,
                                measurement(
                                    prob,
                                    source.coupling() == Coupling::Sample,
                                    ctx.seed,
                                    stream,
                                    scan.sequence,
                                    j as u64,
                                ),
                            )
                        })
                    })
                    .collect();
                let (positions, labels): (Vec<[f32; 3]>, Vec<f32>) = drawn.into_iter().flatten().unzip();
                let cloud = PointCloud {
                    positions,
                    fields: [(TRAVERSABILITY.to_string(), labels)].into(),
                    ..Default::default()
                };
                let mut down = downsample(&cloud, ctx.prepare.ds_resolution)?;
                let y: Vec<f32> =
                    down.fields.remove(TRAVERSABILITY).unwrap_or_default().into_iter().map(binarize).collect();
                let n = vec![1.0; y.len()];
                fold_measurements(folds, Support::La3dm, down.positions, &y, &n);
            }
        }
    }
    Ok(())
}

pub fn fold(ctx: &UpdateContext, folds: &mut Folds, name: &str, sources: &[Source]) -> Result<()> {
    match ctx.compat {
        Compat::Exact => fold_exact(ctx, folds, name, sources),
        Compat::La3dm => fold_la3dm(ctx, folds, name, sources),
    }
}
