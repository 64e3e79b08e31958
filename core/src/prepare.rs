//! Training-data preparation: transform, drop non-finite points, voxel
//! downsample, apply `max_range`, sample free space along the beams (or, for
//! dense free space, keep each beam's free segment).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::compat::Compat;
use crate::error::{MapError, Result};
use crate::geometry::Geometry;
use crate::par::{flat_map_ranges, indices_where};
use crate::scan::Scan;
use crate::voxel::{downsample, PointCloud};

/// The preparation parameters, by their original names.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PrepareParams {
    /// Voxel edge of the downsampling (≤ 0: none).
    pub ds_resolution: f64,
    /// Spacing of free-space samples along a beam.
    pub free_resolution: f64,
    /// Hits farther than this from the sensor are dropped (≤ 0: no limit).
    pub max_range: f64,
    pub compat: Compat,
    /// How beams give free-space evidence (not written to map files when the default).
    #[serde(default, skip_serializing_if = "FreeSpace::is_points")]
    pub free_space: FreeSpace,
}

/// How a beam gives free-space evidence.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FreeSpace {
    /// Samples every `free_resolution` along the beam, each a training point (the original's).
    #[default]
    Points,
    /// The whole beam from the sensor to `ell` short of its return,
    /// integrated against the kernel: `∫k / free_resolution`, the limit of
    /// ever finer samples of the same density (see `integrate::FreeField`).
    Dense,
}

impl FreeSpace {
    pub fn is_points(&self) -> bool {
        *self == FreeSpace::Points
    }
}

impl std::str::FromStr for FreeSpace {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "points" => Ok(FreeSpace::Points),
            "dense" => Ok(FreeSpace::Dense),
            _ => Err(format!("unknown free-space mode `{s}` (points | dense)")),
        }
    }
}

impl PrepareParams {
    pub fn validate(&self) -> Result<()> {
        if self.ds_resolution.is_nan() {
            return Err(MapError::param("ds_resolution", "is NaN"));
        }
        if !(self.free_resolution.is_finite() && self.free_resolution > 0.0) {
            return Err(MapError::param("free_resolution", format!("must be positive, got {}", self.free_resolution)));
        }
        if self.max_range.is_nan() {
            return Err(MapError::param("max_range", "is NaN"));
        }
        if self.free_space == FreeSpace::Dense && self.compat == Compat::La3dm {
            return Err(MapError::param(
                "free_space",
                "dense free space needs `compat: exact` (la3dm reproduces the original's point samples)",
            ));
        }
        Ok(())
    }
}

/// A scan ready for the layers, in the map frame.
#[derive(Clone, Debug, Default)]
pub struct PreparedScan {
    /// 0-based number of this scan in the map's history (seeds the coupling RNG).
    pub sequence: u64,
    pub origin: [f32; 3],
    /// Downsampled finite hits, at any range.
    pub hits: PointCloud,
    /// Per hit: within `max_range` of the origin.
    pub in_range: Vec<bool>,
    /// Downsampled free-space samples (class 0, occupancy 0); none for dense
    /// free space, whose evidence is the beams to the in-range hits.
    pub free: Vec<[f32; 3]>,
    /// The finite raw points in the map frame, before downsampling.
    pub raw_positions: Vec<[f32; 3]>,
    /// Points dropped because a coordinate was NaN or infinite.
    pub dropped_non_finite: usize,
}

impl PreparedScan {
    /// Indices of the hits within range.
    pub fn in_range_hits(&self) -> impl Iterator<Item = usize> + '_ {
        self.in_range.iter().enumerate().filter(|(_, &r)| r).map(|(i, _)| i)
    }
}

fn channel_len_ok(name: &str, len: usize, points: usize, seq: u64) -> Result<()> {
    if len != points {
        return Err(MapError::BadScan { scan: seq, reason: format!("{name} has {len} values for {points} points") });
    }
    Ok(())
}

/// Free-space samples along the beam from `origin` to `hit`: every `step`
/// from the origin, plus one `step` short of the hit (and the origin itself
/// with `with_origin`), in that order.
fn free_samples(origin: [f32; 3], hit: [f32; 3], step: f64, with_origin: bool) -> impl Iterator<Item = [f32; 3]> {
    let o = [origin[0] as f64, origin[1] as f64, origin[2] as f64];
    let d = [hit[0] as f64 - o[0], hit[1] as f64 - o[1], hit[2] as f64 - o[2]];
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let at = move |t: f64| {
        let s = t / len;
        [(o[0] + d[0] * s) as f32, (o[1] + d[1] * s) as f32, (o[2] + d[2] * s) as f32]
    };
    // `t += step` accumulates as the original does, so samples fall where its do.
    let along = std::iter::successors(Some(step), move |t| Some(t + step)).take_while(move |&t| len > 0.0 && t < len);
    let last = (len > 0.0 && len > step).then(|| at(len - step));
    with_origin.then_some(origin).into_iter().chain(along.map(at)).chain(last)
}

/// How far a pose's rotation may be from orthonormal (poses from files carry rounding).
const RIGID_TOLERANCE: f64 = 1e-3;

/// The most free-space samples one scan may make (12 bytes each before downsampling).
const MAX_FREE_SAMPLES: usize = 1 << 28;

/// Hits per task of the free-space sampling.
const SAMPLE_CHUNK: usize = 2048;

/// What preparation does with one return.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Fate {
    Keep,
    NonFinite,
    /// Beyond `max_range` (dropped before downsampling in `exact`).
    Far,
    OutsideKeys,
}

/// Prepares one scan. Fails, touching nothing, on mismatched channels or
/// points outside the key range.
pub fn prepare(scan: &Scan, sequence: u64, params: &PrepareParams, geometry: &Geometry) -> Result<PreparedScan> {
    let n = scan.points.len();
    if let Some(l) = &scan.labels {
        channel_len_ok("labels", l.len(), n, sequence)?;
    }
    for (name, v) in &scan.fields {
        channel_len_ok(&format!("field `{name}`"), v.len(), n, sequence)?;
    }
    if !scan.origin.iter().all(|v| v.is_finite()) {
        return Err(MapError::BadScan {
            scan: sequence,
            reason: format!("sensor origin {:?} is not finite", scan.origin),
        });
    }
    if let Some(why) = scan.to_map.non_rigid(RIGID_TOLERANCE) {
        return Err(MapError::BadScan { scan: sequence, reason: format!("its pose is no rigid motion: {why}") });
    }
    let origin = [scan.origin[0] as f32, scan.origin[1] as f32, scan.origin[2] as f32];
    if !geometry.in_range(origin) {
        return Err(MapError::BadScan {
            scan: sequence,
            reason: format!("sensor origin {origin:?} is outside the key range"),
        });
    }

    let world: Vec<[f32; 3]> = if scan.to_map.is_identity() {
        scan.points.clone()
    } else {
        scan.points.par_iter().map(|&p| scan.to_map.apply_f32(p)).collect()
    };
    // exact: `max_range` is a property of each return, applied before
    // downsampling; la3dm keeps every point (its traversability input ignores
    // the range) and applies the range to voxel centroids, as the original.
    let max_sq = params.max_range * params.max_range;
    let within = |p: &[f32; 3]| {
        let d2: f64 = (0..3).map(|a| (p[a] as f64 - origin[a] as f64).powi(2)).sum();
        params.max_range <= 0.0 || d2 <= max_sq
    };
    let range_first = params.compat == Compat::Exact;
    let finite = |p: &[f32; 3]| p.iter().all(|v| v.is_finite());
    // What becomes of each return; dropped far returns never fail the key-range check.
    let fate: Vec<Fate> = world
        .par_iter()
        .map(|p| {
            if !finite(p) {
                Fate::NonFinite
            } else if range_first && !within(p) {
                Fate::Far
            } else if !geometry.in_range(*p) {
                Fate::OutsideKeys
            } else {
                Fate::Keep
            }
        })
        .collect();
    // Non-finite and outside-the-key-range returns, counted in one pass.
    let (non_finite, outside) = fate
        .par_iter()
        .map(|&f| ((f == Fate::NonFinite) as usize, (f == Fate::OutsideKeys) as usize))
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    if outside > 0 {
        let bad = fate.iter().position(|&f| f == Fate::OutsideKeys).expect("counted");
        let p = world[bad];
        return Err(MapError::BadScan {
            scan: sequence,
            reason: format!(
                "point {bad} at ({}, {}, {}) is outside the key range (±{:.0} m)",
                p[0],
                p[1],
                p[2],
                geometry.limit_m()
            ),
        });
    }
    if n > 0 && non_finite == n {
        return Err(MapError::BadScan { scan: sequence, reason: format!("all {n} points are NaN or infinite") });
    }
    let keep = indices_where(fate.len(), |i| fate[i] == Fate::Keep);
    let pick_f = |v: &Vec<f32>| keep.par_iter().map(|&i| v[i]).collect::<Vec<f32>>();
    let raw = PointCloud {
        positions: keep.par_iter().map(|&i| world[i]).collect(),
        labels: scan.labels.as_ref().map(|l| keep.par_iter().map(|&i| l[i]).collect()),
        fields: scan.fields.iter().map(|(k, v)| (k.clone(), pick_f(v))).collect(),
    };
    let hits = downsample(&raw, params.ds_resolution)?;

    let in_range: Vec<bool> = hits.positions.par_iter().map(within).collect();

    // Dense free space: the beams themselves are the free evidence (`integrate::FreeField`).
    let free = match params.free_space {
        FreeSpace::Points => sample_free_space(&hits, &in_range, origin, sequence, params)?,
        FreeSpace::Dense => Vec::new(),
    };
    Ok(PreparedScan {
        sequence,
        origin,
        hits,
        in_range,
        free,
        raw_positions: raw.positions,
        dropped_non_finite: non_finite,
    })
}

/// Free-space samples along the beams of the in-range hits, downsampled.
fn sample_free_space(
    hits: &PointCloud,
    in_range: &[bool],
    origin: [f32; 3],
    sequence: u64,
    params: &PrepareParams,
) -> Result<Vec<[f32; 3]>> {
    let with_origin = params.compat == Compat::La3dm;
    // Counted before they are made: a fine free_resolution over long beams would not fit in memory.
    let expected: f64 = (0..hits.len())
        .into_par_iter()
        .filter(|&i| in_range[i])
        .map(|i| {
            let d: f64 = (0..3).map(|a| (hits.positions[i][a] as f64 - origin[a] as f64).powi(2)).sum::<f64>().sqrt();
            d / params.free_resolution + 2.0
        })
        .sum();
    if expected > MAX_FREE_SAMPLES as f64 {
        return Err(MapError::BadScan {
            scan: sequence,
            reason: format!(
                "free_resolution {} gives about {:.0} free-space samples (at most {MAX_FREE_SAMPLES}): raise \
                 free_resolution or set max_range",
                params.free_resolution, expected
            ),
        });
    }
    let samples = flat_map_ranges(hits.len(), SAMPLE_CHUNK, |range, out| {
        for i in range.filter(|&i| in_range[i]) {
            out.extend(free_samples(origin, hits.positions[i], params.free_resolution, with_origin));
        }
    });
    Ok(downsample(&PointCloud { positions: samples, ..Default::default() }, params.ds_resolution)?.positions)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(compat: Compat) -> PrepareParams {
        PrepareParams {
            ds_resolution: -1.0,
            free_resolution: 0.5,
            max_range: 8.0,
            compat,
            free_space: FreeSpace::Points,
        }
    }

    #[test]
    fn free_samples_follow_the_beam_rule() {
        let xs: Vec<f32> = free_samples([0.0; 3], [1.2, 0.0, 0.0], 0.5, false).map(|p| p[0]).collect();
        assert_eq!(xs.len(), 3);
        for (x, want) in xs.iter().zip([0.5, 1.0, 0.7]) {
            assert!((x - want).abs() < 1e-6, "{xs:?}");
        }
        let v: Vec<[f32; 3]> = free_samples([0.0; 3], [0.4, 0.0, 0.0], 0.5, true).collect();
        assert_eq!(v, vec![[0.0; 3]]);
        let at_origin: Vec<[f32; 3]> = free_samples([1.0; 3], [1.0; 3], 0.5, true).collect();
        assert_eq!(at_origin, vec![[1.0; 3]]);
    }

    #[test]
    fn non_finite_points_are_dropped_and_far_hits_get_no_free_samples() {
        let g = Geometry::new(0.1, 3).unwrap();
        let mut scan = Scan::in_map_frame(vec![[1.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0], [9.0, 0.0, 0.0]], [0.0; 3]);
        scan.labels = Some(vec![1, 2, 3]);
        // exact: the 9 m return is beyond max_range and dropped before downsampling.
        let p = prepare(&scan, 0, &params(Compat::Exact), &g).unwrap();
        assert_eq!(p.dropped_non_finite, 1);
        assert_eq!(p.hits.len(), 1);
        assert_eq!(p.in_range, vec![true]);
        assert_eq!(p.free.len(), 2); // 0.5 and 1.0 - 0.5 on the first beam
                                     // la3dm keeps it (its traversability input ignores the range) but gives it no free samples.
        let la = prepare(&scan, 0, &params(Compat::La3dm), &g).unwrap();
        assert_eq!(la.in_range, vec![true, false]);
        assert_eq!(la.free.len(), 3); // plus the origin, once (voxel-merged duplicates stay separate without ds)
    }

    #[test]
    fn mismatched_channels_and_far_points_are_errors() {
        let g = Geometry::new(0.1, 3).unwrap();
        let mut scan = Scan::in_map_frame(vec![[1.0, 0.0, 0.0]], [0.0; 3]);
        scan.labels = Some(vec![1, 2]);
        assert!(prepare(&scan, 3, &params(Compat::Exact), &g).unwrap_err().to_string().contains("scan 3"));
        let scan = Scan::in_map_frame(vec![[1.0e9, 0.0, 0.0]], [0.0; 3]);
        let unlimited = PrepareParams { max_range: -1.0, ..params(Compat::Exact) };
        assert!(prepare(&scan, 0, &unlimited, &g).is_err());
        assert!(prepare(&scan, 0, &params(Compat::La3dm), &g).is_err());
        // Beyond max_range in exact mode: dropped like any far return.
        assert_eq!(prepare(&scan, 0, &params(Compat::Exact), &g).unwrap().hits.len(), 0);
    }

    #[test]
    fn scans_that_would_give_wrong_or_empty_maps_are_errors() {
        use crate::transform::Transform;
        let g = Geometry::new(0.1, 3).unwrap();
        let p = params(Compat::Exact);
        let mut scan = Scan::in_map_frame(vec![[1.0, 0.0, 0.0]], [0.0; 3]);
        scan.to_map = Transform::from_row_major(&[2.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0]);
        assert!(prepare(&scan, 4, &p, &g).unwrap_err().to_string().contains("scaled"));
        scan.to_map = Transform::from_row_major(&[0.0; 12]);
        assert!(prepare(&scan, 4, &p, &g).unwrap_err().to_string().contains("rigid"));
        scan.to_map = Transform::from_row_major(&[-1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        assert!(prepare(&scan, 4, &p, &g).unwrap_err().to_string().contains("reflection"));
        let nan = Scan::in_map_frame(vec![[f32::NAN; 3]; 5], [0.0; 3]);
        assert!(prepare(&nan, 2, &p, &g).unwrap_err().to_string().contains("all 5 points"));
        let far: Vec<[f32; 3]> = (0..2000).map(|i| [1000.0, i as f32 * 0.2, 0.0]).collect();
        let fine = PrepareParams { free_resolution: 0.001, max_range: -1.0, ..p };
        let e = prepare(&Scan::in_map_frame(far, [0.0; 3]), 0, &fine, &g).unwrap_err().to_string();
        assert!(e.contains("free_resolution") && e.contains("max_range"), "{e}");
    }
}
