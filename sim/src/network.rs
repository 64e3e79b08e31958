//! A stand-in for the segmentation network: turns per-point ground truth into
//! realistic noisy predictions.
//!
//! Each observed point gets an error score made of
//! - a smooth 3-D noise field over the world (blobs of about `blob_scale_m`),
//!   mostly new in every frame (so fusing frames helps) with a
//!   `persistent_error_share` that is the same in every frame;
//! - a little independent per-point noise;
//! - `range_error_growth` × range (far points are harder);
//! - a per-class difficulty (thin and rare classes are harder);
//! - a boundary bonus for points within `boundary_width_m` of another class.
//!
//! In every frame exactly the `(1 − accuracy)` share of points with the highest
//! scores is wrong, which realises the configured accuracy. A wrong boundary
//! point usually takes its neighbour's class, other wrong points take a
//! confusable class (road↔sidewalk, terrain↔vegetation, gravel↔terrain, ...),
//! chosen per blob so that a whole blob is wrong the same way. Traversability
//! has its own score, whose blob field shares half its pattern with the semantic
//! one (errors partly correlated), and errs more where geometry, not the class,
//! makes a surface untraversable. Friction is measured with Gaussian noise.

use rayon::prelude::*;

use super::classes::{class_is_traversable, confusable_with, difficulty, SurfaceTruth};
use super::config::NetworkConfig;
use super::hash::{combine, gaussian, key, unit, value_noise3, Stream};
use super::scene::Hit;

/// One point as the network sees it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Observation {
    /// Noiseless world position.
    pub point: [f64; 3],
    /// Distance from the sensor (m).
    pub range: f64,
    pub truth: SurfaceTruth,
    /// The nearest observed point of another class within the boundary width:
    /// its class and distance.
    pub other_class: Option<(u32, f64)>,
    /// Distance to the nearest observed point of opposite traversability within
    /// the boundary width.
    pub other_traversability: Option<f64>,
}

impl Observation {
    /// A ray hit with its truth and its nearest other-class and
    /// opposite-traversability neighbours (`ObservedImage::neighbours`).
    pub(crate) fn of(
        hit: &Hit,
        truth: SurfaceTruth,
        (other_class, other_traversability): (Option<(u32, f64)>, Option<f64>),
    ) -> Self {
        Observation { point: hit.point, range: hit.t, truth, other_class, other_traversability }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Prediction {
    pub class: u32,
    pub traversable: bool,
    /// Measured friction coefficient, NaN where the material has none.
    pub friction: f32,
}

/// Which sensor a frame comes from: its per-point noise is independent of the
/// other sensor's, while both share the frame's error blobs.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Sensor {
    Lidar = 0,
    Camera = 1,
}

/// Weights of the error-score terms, in units of the blob field's deviation.
const POINT_NOISE: f64 = 0.15;
const BOUNDARY_BONUS: f64 = 2.5;
const GEOMETRIC_TRAVERSABILITY_BONUS: f64 = 0.6;
/// Share of the traversability blob pattern taken from the semantic one.
const SHARED_BLOB: f64 = 0.5;

pub(crate) struct NetworkSimulator<'a> {
    pub config: &'a NetworkConfig,
    pub seed: u64,
}

impl NetworkSimulator<'_> {
    /// Predictions for the observations of frame `frame`, in order.
    pub(crate) fn predict(&self, observations: &[Observation], frame: usize, sensor: Sensor) -> Vec<Prediction> {
        let c = self.config;
        let frame_key = |stream| key(self.seed, stream, frame as u64);
        let keys = BlobKeys {
            semantic: frame_key(Stream::SemanticBlob),
            semantic_static: key(self.seed, Stream::SemanticStaticBlob, 0),
            traversability: frame_key(Stream::TraversabilityBlob),
            traversability_static: key(self.seed, Stream::TraversabilityStaticBlob, 0),
        };
        let sensor_frame = (frame as u64) << 1 | sensor as u64;
        let point_keys = (
            key(self.seed, Stream::SemanticPointNoise, sensor_frame),
            key(self.seed, Stream::TraversabilityPointNoise, sensor_frame),
        );
        let scores: Vec<(f64, f64)> =
            observations.par_iter().enumerate().map(|(i, o)| self.scores(o, &keys, point_keys, i as u64)).collect();
        let semantic_wrong = highest(&scores.iter().map(|s| s.0).collect::<Vec<_>>(), 1.0 - c.semantic_accuracy);
        let traversability_wrong =
            highest(&scores.iter().map(|s| s.1).collect::<Vec<_>>(), 1.0 - c.traversability_accuracy);
        let choice_key = frame_key(Stream::ConfusionChoice);
        let friction_key = key(self.seed, Stream::FrictionNoise, sensor_frame);
        observations
            .par_iter()
            .enumerate()
            .map(|(i, o)| {
                let class = if semantic_wrong[i] { self.wrong_class(o, choice_key, i as u64) } else { o.truth.class };
                let traversable = o.truth.traversable != traversability_wrong[i];
                let noise = c.friction_noise_std * gaussian(combine(friction_key, i as u64));
                let friction =
                    if o.truth.friction.is_nan() { f32::NAN } else { (o.truth.friction as f64 + noise) as f32 };
                Prediction { class, traversable, friction }
            })
            .collect()
    }

    fn scores(&self, o: &Observation, keys: &BlobKeys, point_keys: (u64, u64), i: u64) -> (f64, f64) {
        let c = self.config;
        let s = 1.0 / c.blob_scale_m;
        let q = [o.point[0] * s, o.point[1] * s, o.point[2] * s];
        let (fresh, kept) = ((1.0 - c.persistent_error_share).sqrt(), c.persistent_error_share.sqrt());
        let semantic_blob = value_noise3(keys.semantic, q);
        let semantic_static = value_noise3(keys.semantic_static, q);
        let own = (1.0 - SHARED_BLOB * SHARED_BLOB).sqrt();
        let trav_blob = SHARED_BLOB * semantic_blob + own * value_noise3(keys.traversability, q);
        let trav_static = SHARED_BLOB * semantic_static + own * value_noise3(keys.traversability_static, q);
        let range = c.range_error_growth * o.range;
        let near_edge = |d: f64| {
            if c.boundary_width_m > 0.0 {
                BOUNDARY_BONUS * (1.0 - d / c.boundary_width_m).max(0.0)
            } else {
                0.0
            }
        };
        let semantic = fresh * semantic_blob
            + kept * semantic_static
            + POINT_NOISE * gaussian(combine(point_keys.0, i))
            + range
            + difficulty(o.truth.class)
            + o.other_class.map_or(0.0, |(_, d)| near_edge(d));
        let geometric = o.truth.traversable != class_is_traversable(o.truth.class);
        let traversability = fresh * trav_blob
            + kept * trav_static
            + POINT_NOISE * gaussian(combine(point_keys.1, i))
            + range
            + if geometric { GEOMETRIC_TRAVERSABILITY_BONUS } else { 0.0 }
            + o.other_traversability.map_or(0.0, near_edge);
        (semantic, traversability)
    }

    /// The class a wrong prediction takes: the neighbour's near a boundary (more
    /// likely the closer it is), else a confusable class chosen per blob cell.
    fn wrong_class(&self, o: &Observation, choice_key: u64, i: u64) -> u32 {
        if let Some((other, d)) = o.other_class {
            let closeness = 1.0 - d / self.config.boundary_width_m.max(1e-9);
            if unit(combine(choice_key ^ 0x5555, i)) < 0.3 + 0.7 * closeness {
                return other;
            }
        }
        let s = 1.0 / self.config.blob_scale_m;
        let cell = o.point.map(|v| (v * s).floor() as i64 as u64);
        let u = unit(combine(combine(combine(choice_key, cell[0]), cell[1]), cell[2]));
        let targets = confusable_with(o.truth.class);
        let total: f64 = targets.iter().map(|t| t.1).sum();
        let mut acc = 0.0;
        for &(class, weight) in targets {
            acc += weight / total;
            if u < acc {
                return class;
            }
        }
        targets[targets.len() - 1].0
    }
}

struct BlobKeys {
    semantic: u64,
    semantic_static: u64,
    traversability: u64,
    traversability_static: u64,
}

/// Marks the `round(share · n)` highest scores (ties broken by index, so the
/// choice is deterministic).
fn highest(scores: &[f64], share: f64) -> Vec<bool> {
    let n = scores.len();
    let k = ((share * n as f64).round() as usize).min(n);
    let mut marked = vec![false; n];
    if k == 0 {
        return marked;
    }
    let mut order: Vec<(f64, u32)> = scores.iter().enumerate().map(|(i, &s)| (s, i as u32)).collect();
    order.select_nth_unstable_by(k - 1, |a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    for &(_, i) in &order[..k] {
        marked[i as usize] = true;
    }
    marked
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::classes::class;

    #[test]
    fn highest_marks_exactly_the_share() {
        let scores: Vec<f64> = (0..1000).map(|i| ((i * 37) % 101) as f64).collect();
        let marked = highest(&scores, 0.2);
        assert_eq!(marked.iter().filter(|&&m| m).count(), 200);
        let min_marked = scores.iter().zip(&marked).filter(|(_, &m)| m).map(|(s, _)| *s).fold(f64::INFINITY, f64::min);
        let max_unmarked = scores.iter().zip(&marked).filter(|(_, &m)| !m).map(|(s, _)| *s).fold(0.0, f64::max);
        assert!(min_marked >= max_unmarked);
        assert!(highest(&scores, 0.0).iter().all(|&m| !m));
        assert!(highest(&scores, 1.0).iter().all(|&m| m));
    }

    #[test]
    fn errors_grow_with_range_and_come_in_blobs() {
        let config = NetworkConfig::default();
        let net = NetworkSimulator { config: &config, seed: 11 };
        let truth = SurfaceTruth { class: class::TERRAIN, traversable: true, friction: 0.45 };
        // A line of points on the ground, 2 cm apart, at ranges from 2 to 42 m.
        let observations: Vec<Observation> = (0..2000)
            .map(|i| {
                let x = 2.0 + i as f64 * 0.02;
                Observation { point: [x, 0.0, 0.0], range: x, truth, other_class: None, other_traversability: None }
            })
            .collect();
        let predictions = net.predict(&observations, 3, Sensor::Lidar);
        let wrong: Vec<bool> = predictions.iter().map(|p| p.class != class::TERRAIN).collect();
        let rate = |r: &[bool]| r.iter().filter(|&&w| w).count() as f64 / r.len() as f64;
        assert!((rate(&wrong) - 0.2).abs() < 0.001);
        assert!(rate(&wrong[1000..]) > rate(&wrong[..1000]), "far points err more");
        // Neighbours agree far more often than independent errors would.
        let same = wrong.windows(2).filter(|w| w[0] == w[1]).count() as f64 / 1999.0;
        assert!(same > 0.9, "{same}");
        for p in &predictions {
            assert!((p.friction - 0.45).abs() < 0.3);
        }
        // Another frame errs elsewhere.
        let other = net.predict(&observations, 4, Sensor::Lidar);
        let differ = predictions.iter().zip(&other).filter(|(a, b)| a.class != b.class).count();
        assert!(differ > 100, "{differ}");
    }
}
