//! `mlmap label`: self-supervised traversability labels (the paper's labelling
//! pipeline) on the synthetic world and on SemanticKITTI sequences.
//!
//! **Synthetic world.** The LiDAR sweeps are fused into a 2.5-D elevation map
//! (`mlmap-labeling`), the slope / step / roughness filters give a
//! traversability grid, and the grid is projected into every camera frame
//! through its depth image and pose. As in the paper, the map used for camera
//! frame `t` is built from the LiDAR frames `t..=t+l` (`label.window=l`,
//! default 8: the frames ahead of the camera are the ones that see the ground it
//! looks at); `label.window=all` uses one global map of every frame instead.
//! The geometric labels are then ANDed with the semantic traversability of the
//! simulated network's classes (`pred_class`, the label set's traversable /
//! untraversable classes): the paper's semantic noise filtering. Both label
//! sets are scored against the world's exact `truth_traversable` images, per
//! pixel where both are known, pooled over all frames
//! ([`mlmap_labeling::TraversabilityIou`]).
//!
//! Points more than `label.ignore_above` (default 1.0 m: 2 m above the ground
//! for the 1 m LiDAR mount) above their sensor are not fused, so the ground
//! under tree crowns stays ground in the 2.5-D map; camera pixels that see a
//! surface above that ceiling are labelled untraversable (see
//! [`LabelOptions::ignore_above`]).
//!
//! Everything is run twice: with the exact poses, and with **estimated poses**:
//! the exact poses corrupted by a seeded dead-reckoning drift ([`DriftModel`]):
//! each relative motion between consecutive frames gets Gaussian errors whose
//! standard deviations grow with the distance travelled in that step
//! (translation per axis, yaw, roll/pitch), and the errors are chained along
//! the trajectory like odometry, so the absolute error is a random walk that
//! grows with the distance from the first frame.
//!
//! **SemanticKITTI.** One global elevation map from all configured scans with
//! their poses, the traversability grid with the KITTI config, and a
//! bird's-eye IoU against a grid derived from the ground-truth labels: a cell
//! is GT-traversable when the majority of its labelled points (class ≠ 0)
//! belong to the label set's traversable classes; cells without labelled
//! points, and cells the elevation map does not know, are ignored. The
//! network's predictions in the same bird's-eye rule are scored as a
//! reference. The shared data has no `image_2` folder, so nothing is projected.
//!
//! Label images are written with the values 0 / 1 / 255 as grey levels.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use image::{Rgb, RgbImage};
use mlmap_core::Transform;
use mlmap_datasets::synthetic::{CameraFrame, LidarFrame};
use mlmap_datasets::LabelSet;
use mlmap_labeling::{
    and_with_semantic_traversability, compute_traversability, image_out, project_traversability,
    semantic_traversability, CameraIntrinsics, DepthImage, ElevationMap, GridGeometry, GridLayer, LabelingConfig,
    TraversabilityIou, TraversabilityMap, TRAVERSABLE, UNKNOWN, UNTRAVERSABLE,
};
use rayon::prelude::*;
use serde_json::{json, Value};

use crate::config::{self, RawConfig};
use crate::dataset;

/// The labelling config of the synthetic world (`config/labeling/synthetic.yaml`).
pub const SYNTHETIC_CONFIG: &str = include_str!("../config/labeling/synthetic.yaml");

/// Seeded odometry drift that turns exact poses into "estimated" ones.
///
/// For every step `k-1 → k` of length `d` (m) the relative motion
/// `T_{k-1}⁻¹ T_k` is multiplied by an error transform with independent
/// Gaussian components: translation `N(0, (translation_per_m · d)²)` on each
/// axis, yaw `N(0, (yaw_per_m · d)²)`, roll and pitch `N(0, (tilt_per_m · d)²)`;
/// the estimate is the chain of the noisy relative motions from the exact
/// first pose. The defaults (1 % of the distance, 0.002 rad/m yaw,
/// 0.0005 rad/m roll/pitch) are those of a decent wheel/LiDAR odometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriftModel {
    pub seed: u64,
    pub translation_per_m: f64,
    pub yaw_per_m: f64,
    pub tilt_per_m: f64,
}

impl Default for DriftModel {
    fn default() -> Self {
        DriftModel { seed: 1, translation_per_m: 0.01, yaw_per_m: 0.002, tilt_per_m: 0.0005 }
    }
}

/// Options of `mlmap label` (the `--set label.*=...` keys).
#[derive(Clone, Debug, PartialEq)]
pub struct LabelOptions {
    /// LiDAR frames after the camera frame fused into its map; `None` = one global map.
    pub window: Option<usize>,
    /// LiDAR frames before the camera frame also fused into its map (the paper: 0).
    pub before: usize,
    /// The headline labels (written as `labels/`, printed as the main IoU).
    pub filter: SemanticFilter,
    pub drift: DriftModel,
    /// Write per-frame PNGs (the grids and the summary are always written).
    pub frame_images: bool,
    /// Points higher than this above their sensor are not fused (the robot's
    /// clearance; `ignore_points_above` of the original elevation mapping), and
    /// camera pixels whose point lies above it (sensor height of the camera
    /// frame) are untraversable (m; `None` = keep every point, label by the cell).
    pub ignore_above: Option<f64>,
}

impl Default for LabelOptions {
    fn default() -> Self {
        LabelOptions {
            window: Some(8),
            before: 0,
            filter: SemanticFilter::None,
            drift: DriftModel::default(),
            frame_images: true,
            ignore_above: Some(1.0),
        }
    }
}

/// The keys `--set` accepts for `mlmap label` besides the dataset keys.
pub const LABEL_KEYS: &str = "label.window (frames or `all`), label.before (frames), label.semantic (none | pixel | cells: the headline labels), label.drift_seed, \
label.drift_translation (per m), label.drift_yaw (rad per m), label.drift_tilt (rad per m), label.frame_images (bool), label.ignore_above (m above the sensor, or none)";

/// Splits `--set` assignments into the dataset's ones and the `label.*` options.
pub fn split_sets(sets: &[String]) -> Result<(Vec<String>, LabelOptions)> {
    let mut rest = Vec::new();
    let mut o = LabelOptions::default();
    for s in sets {
        let Some((key, value)) = s.split_once('=') else {
            rest.push(s.clone());
            continue;
        };
        let key = key.trim();
        if !key.starts_with("label.") {
            rest.push(s.clone());
            continue;
        }
        let value = value.trim();
        let float = || value.parse::<f64>().map_err(|_| anyhow!("--set {s}: `{value}` is not a number"));
        let boolean = || value.parse::<bool>().map_err(|_| anyhow!("--set {s}: expected true or false"));
        match key {
            "label.window" => {
                o.window = if value == "all" {
                    None
                } else {
                    Some(value.parse().map_err(|_| anyhow!("--set {s}: expected a frame count or `all`"))?)
                }
            }
            "label.before" => o.before = value.parse().map_err(|_| anyhow!("--set {s}: expected a frame count"))?,
            "label.semantic" => {
                o.filter =
                    SemanticFilter::parse(value).ok_or_else(|| anyhow!("--set {s}: expected none, pixel or cells"))?
            }
            "label.frame_images" => o.frame_images = boolean()?,
            "label.ignore_above" => {
                o.ignore_above = if value == "none" { None } else { Some(non_negative(s, float()?)?) }
            }
            "label.drift_seed" => {
                o.drift.seed = value.parse().map_err(|_| anyhow!("--set {s}: expected a non-negative integer"))?
            }
            "label.drift_translation" => o.drift.translation_per_m = non_negative(s, float()?)?,
            "label.drift_yaw" => o.drift.yaw_per_m = non_negative(s, float()?)?,
            "label.drift_tilt" => o.drift.tilt_per_m = non_negative(s, float()?)?,
            _ => bail!("--set {s}: unknown label option `{key}` (known: {LABEL_KEYS})"),
        }
    }
    Ok((rest, o))
}

fn non_negative(s: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        bail!("--set {s}: must be a non-negative number")
    }
}

/// A standard normal draw for `(seed, stream, frame)` (Box–Muller on the core's hash RNG).
fn normal(seed: u64, stream: u64, frame: u64) -> f64 {
    let u1 = mlmap_core::rng::uniform(seed, stream, frame, 0).max(1e-300);
    let u2 = mlmap_core::rng::uniform(seed, stream, frame, 1);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// `[R | t]` with `R = Rz(yaw) · Ry(pitch) · Rx(roll)`.
fn rigid(t: [f64; 3], roll: f64, pitch: f64, yaw: f64) -> Transform {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Transform::from_row_major(&[
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        t[0],
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        t[1],
        -sp,
        cp * sr,
        cp * cr,
        t[2],
    ])
}

/// The exact poses corrupted by the drift model (see [`DriftModel`]); the first pose stays exact.
pub fn estimated_poses(exact: &[Transform], model: &DriftModel) -> Vec<Transform> {
    let mut out: Vec<Transform> = Vec::with_capacity(exact.len());
    for (k, pose) in exact.iter().enumerate() {
        if k == 0 {
            out.push(*pose);
            continue;
        }
        let relative = exact[k - 1].inverse().compose(pose);
        let d = {
            let t = relative.translation();
            (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt()
        };
        let g = |stream: u64| normal(model.seed, stream, k as u64);
        let st = model.translation_per_m * d;
        let error = rigid(
            [g(1) * st, g(2) * st, g(3) * st],
            g(4) * model.tilt_per_m * d,
            g(5) * model.tilt_per_m * d,
            g(6) * model.yaw_per_m * d,
        );
        let previous = out[k - 1];
        out.push(previous.compose(&relative.compose(&error)));
    }
    out
}

fn distance(a: &Transform, b: &Transform) -> f64 {
    let (p, q) = (a.translation(), b.translation());
    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
}

/// IoU numbers as JSON (`null` where undefined).
pub fn iou_json(iou: &TraversabilityIou) -> Value {
    json!({
        "untraversable_iou": iou.untraversable_iou(),
        "traversable_iou": iou.traversable_iou(),
        "mean_iou": iou.mean_iou(),
        "pixel_accuracy": iou.pixel_accuracy(),
        "evaluated": iou.evaluated_pixels(),
        "confusion_truth_by_prediction": iou.confusion(),
    })
}

/// Runs `mlmap label`: reads the dataset config, labels, writes into `out`, returns the summary.
pub fn run(dataset_file: &Path, method: Option<&Path>, sets: &[String], out: &Path) -> Result<Value> {
    let (dataset_sets, options) = split_sets(sets)?;
    let cfg = config::load(None, Some(dataset_file), &dataset_sets)?;
    for w in &cfg.warnings {
        eprintln!("warning: {w}");
    }
    run_config(&cfg, method, &options, out)
}

/// [`run`] on a loaded dataset configuration.
pub fn run_config(cfg: &RawConfig, method: Option<&Path>, options: &LabelOptions, out: &Path) -> Result<Value> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let format = dataset::format(cfg)?;
    let labeling = |default: &str| -> Result<(LabelingConfig, String)> {
        match method {
            Some(p) => Ok((
                LabelingConfig::from_file(p).with_context(|| format!("labelling config {}", p.display()))?,
                p.display().to_string(),
            )),
            None if default == "synthetic" => Ok((
                LabelingConfig::from_yaml_str(SYNTHETIC_CONFIG, "config/labeling/synthetic.yaml (built in)")?,
                "config/labeling/synthetic.yaml (built in)".to_string(),
            )),
            None => Ok((LabelingConfig::builtin(default)?, format!("config/labeling/{default}.yaml (built in)"))),
        }
    };
    let summary = match format.as_str() {
        "synthetic" => {
            let (lc, name) = labeling("synthetic")?;
            let mut v = run_synthetic(cfg, &lc, options, out)?;
            v["labeling_config"] = json!(name);
            v
        }
        "semantickitti" => {
            let (lc, name) = labeling("kitti")?;
            let mut v = run_kitti(cfg, &lc, out)?;
            v["labeling_config"] = json!(name);
            v
        }
        "tartanair" => {
            let (lc, name) = labeling("tartan_air")?;
            let mut v = run_tartanair(cfg, &lc, options, out)?;
            v["labeling_config"] = json!(name);
            v
        }
        other => bail!("mlmap label works on the synthetic world, SemanticKITTI and TartanAir, not on `{other}` data"),
    };
    let path = out.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(summary)
}

/// An elevation map with the config's parameters, not robot-centric, centred at `center`.
fn new_map(lc: &LabelingConfig, center: [f64; 2]) -> Result<ElevationMap> {
    let params = mlmap_labeling::ElevationMapParams { robot_centric: false, ..lc.elevation_map.clone() };
    Ok(ElevationMap::new(params, center)?)
}

/// A fused window: the traversability grid and, per cell, the network's votes
/// `[traversable, untraversable]` from the LiDAR points' predicted classes.
struct Fused {
    trav: TraversabilityMap,
    votes: Vec<[u32; 2]>,
}

/// Fuses the given LiDAR frames (sensor-frame points) with the given poses.
fn fuse(
    lc: &LabelingConfig,
    center: [f64; 2],
    frames: &[LidarFrame],
    poses: &[Transform],
    range: std::ops::RangeInclusive<usize>,
    set: &LabelSet,
    ignore_above: Option<f64>,
) -> Result<Fused> {
    let mut map = new_map(lc, center)?;
    let geometry = *map.geometry();
    let mut votes = vec![[0u32; 2]; geometry.len()];
    for k in range {
        let pose = &poses[k];
        let ceiling = ignore_above.map_or(f32::INFINITY, |h| (pose.translation()[2] + h) as f32);
        let points: Vec<[f32; 3]> = frames[k].scan.points.iter().map(|&p| pose.apply_f32(p)).collect();
        let kept: Vec<[f32; 3]> = points.iter().copied().filter(|p| p[2] <= ceiling).collect();
        map.integrate_points(&kept, pose.translation());
        if let Some(labels) = &frames[k].scan.labels {
            for (p, &l) in points.iter().zip(labels) {
                if p[2] > ceiling {
                    continue;
                }
                let slot = if set.traversable.contains(&l) {
                    0
                } else if set.untraversable.contains(&l) {
                    1
                } else {
                    continue;
                };
                if let Some(i) = geometry.index_of(p[0] as f64, p[1] as f64) {
                    votes[i][slot] += 1;
                }
            }
        }
    }
    Ok(Fused { trav: compute_traversability(&map.elevation_layer(), &lc.traversability)?, votes })
}

/// How the geometric labels are filtered with the network's semantics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SemanticFilter {
    /// No filtering: the geometric labels.
    None,
    /// The paper's rule: AND with the camera frame's own predicted classes, per pixel.
    Pixel,
    /// AND per map cell with the majority vote of the predicted classes of all
    /// LiDAR points that fell into the cell in the fused window.
    Cells,
}

impl SemanticFilter {
    pub const ALL: [SemanticFilter; 3] = [SemanticFilter::None, SemanticFilter::Pixel, SemanticFilter::Cells];

    pub fn key(self) -> &'static str {
        match self {
            SemanticFilter::None => "geometric",
            SemanticFilter::Pixel => "pixel_semantic",
            SemanticFilter::Cells => "cell_semantic",
        }
    }

    pub fn describe(self) -> &'static str {
        match self {
            SemanticFilter::None => "geometric",
            SemanticFilter::Pixel => "+ pixel semantic AND (paper)",
            SemanticFilter::Cells => "+ cell semantic vote AND",
        }
    }

    fn parse(s: &str) -> Option<SemanticFilter> {
        Some(match s {
            "none" | "geometric" => SemanticFilter::None,
            "pixel" => SemanticFilter::Pixel,
            "cells" => SemanticFilter::Cells,
            _ => return None,
        })
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// Labels of one camera frame, one image per [`SemanticFilter`].
fn label_frame(
    lc: &LabelingConfig,
    fused: &Fused,
    camera: &CameraFrame,
    camera_pose: &Transform,
    set: &LabelSet,
    ceiling: Option<f64>,
) -> Result<[Vec<u8>; 3]> {
    let depth = DepthImage::new(camera.width, camera.height, &camera.depth)?;
    let intrinsics = CameraIntrinsics { fx: camera.fx, fy: camera.fy, cx: camera.cx, cy: camera.cy };
    let mut geometric = project_traversability(&fused.trav, &depth, &intrinsics, camera_pose, &lc.projection)?;
    if let Some(ceiling) = ceiling {
        above_ceiling_untraversable(&mut geometric, camera, camera_pose, ceiling);
    }
    let classes: Vec<u32> = camera.pred_class.iter().map(|&c| c as u32).collect();
    let semantic = semantic_traversability(&classes, &set.traversable, &set.untraversable);
    let pixel = and_with_semantic_traversability(&geometric, &semantic)?;
    // The cell vote as a one-cell-per-pixel semantic image, through the same projection.
    let mut voted_map = fused.trav.clone();
    for (score, v) in voted_map.traversability.values_mut().iter_mut().zip(&fused.votes) {
        if !score.is_nan() {
            *score = if v[0] + v[1] == 0 {
                f32::NAN
            } else if v[0] > v[1] {
                1.0
            } else {
                0.0
            };
        }
    }
    voted_map.threshold = 0.5;
    let cell_semantic = project_traversability(&voted_map, &depth, &intrinsics, camera_pose, &lc.projection)?;
    let cells = and_with_semantic_traversability(&geometric, &cell_semantic)?;
    Ok([geometric, pixel, cells])
}

/// Pixels whose back-projected point lies above `ceiling` (map z) are
/// untraversable: they see a surface above the robot's clearance (a canopy, the
/// upper part of a wall), not ground it could drive on; the map, cropped at the
/// same height, holds nothing there and its cell below would say "traversable".
fn above_ceiling_untraversable(labels: &mut [u8], camera: &CameraFrame, camera_pose: &Transform, ceiling: f64) {
    for (i, label) in labels.iter_mut().enumerate() {
        let d = camera.depth[i] as f64;
        if !d.is_finite() || d <= 0.0 {
            continue;
        }
        let (u, v) = ((i % camera.width) as f64, (i / camera.width) as f64);
        let p = camera_pose.apply([(u - camera.cx) / camera.fx * d, (v - camera.cy) / camera.fy * d, d]);
        if p[2] > ceiling {
            *label = UNTRAVERSABLE;
        }
    }
}

struct PoseRun {
    iou: [TraversabilityIou; 3],
    per_frame: Vec<[TraversabilityIou; 3]>,
    labels: Vec<[Vec<u8>; 3]>,
}

#[allow(clippy::too_many_arguments)]
fn label_all(
    lc: &LabelingConfig,
    options: &LabelOptions,
    lidar: &[LidarFrame],
    cameras: &[CameraFrame],
    poses: &[Transform],
    mount: &Transform,
    set: &LabelSet,
    global_center: [f64; 2],
) -> Result<PoseRun> {
    let n = lidar.len();
    let global = match options.window {
        None => Some(fuse(lc, global_center, lidar, poses, 0..=n - 1, set, options.ignore_above)?),
        Some(_) => None,
    };
    let labels: Vec<[Vec<u8>; 3]> = (0..n)
        .into_par_iter()
        .map(|t| {
            let camera_pose = poses[t].compose(mount);
            let local;
            let fused = match (&global, options.window) {
                (Some(g), _) => g,
                (None, Some(l)) => {
                    let c = poses[t].translation();
                    let range = t.saturating_sub(options.before)..=(t + l).min(n - 1);
                    local = fuse(lc, [c[0], c[1]], lidar, poses, range, set, options.ignore_above)?;
                    &local
                }
                (None, None) => unreachable!("a global map exists when there is no window"),
            };
            let ceiling = options.ignore_above.map(|h| poses[t].translation()[2] + h);
            label_frame(lc, fused, &cameras[t], &camera_pose, set, ceiling)
        })
        .collect::<Result<_>>()?;
    let mut run = PoseRun { iou: [TraversabilityIou::new(); 3], per_frame: Vec::new(), labels: Vec::new() };
    for (l, camera) in labels.iter().zip(cameras) {
        let mut frame = [TraversabilityIou::new(); 3];
        for k in 0..3 {
            frame[k].add_frame(&l[k], &camera.truth_traversable)?;
            run.iou[k].merge(&frame[k]);
        }
        run.per_frame.push(frame);
    }
    run.labels = labels;
    Ok(run)
}

fn run_synthetic(cfg: &RawConfig, lc: &LabelingConfig, options: &LabelOptions, out: &Path) -> Result<Value> {
    let world = dataset::synthetic_world(cfg)?;
    let n = world.len();
    if n == 0 {
        bail!("the synthetic world has no frames");
    }
    let set = mlmap_datasets::synthetic::label_set();
    let lidar: Vec<LidarFrame> = (0..n).into_par_iter().map(|i| world.lidar(i)).collect();
    let cameras: Vec<CameraFrame> = (0..n).into_par_iter().map(|i| world.camera(i)).collect();
    let exact: Vec<Transform> = (0..n).map(|i| world.pose(i)).collect();
    let mount = exact[0].inverse().compose(&world.camera_pose(0));
    let estimated = estimated_poses(&exact, &options.drift);
    let (lo, hi) = world.extent();
    let center = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];

    let exact_run = label_all(lc, options, &lidar, &cameras, &exact, &mount, &set, center)?;
    let estimated_run = label_all(lc, options, &lidar, &cameras, &estimated, &mount, &set, center)?;
    let h = options.filter.index();

    // Where the headline labels (exact poses) go wrong, by true class.
    let by_class = errors_by_class(&cameras, &exact_run, h);

    // The network alone (its own traversability head), for reference.
    let mut network = TraversabilityIou::new();
    for c in &cameras {
        network.add_frame(&c.pred_traversable, &c.truth_traversable)?;
    }

    // Pictures: per frame (exact poses) and the global grids.
    let mut written = Vec::new();
    if options.frame_images {
        for dir in ["labels", "labels_geometric", "labels_estimated", "overlay", "errors"] {
            std::fs::create_dir_all(out.join(dir)).with_context(|| format!("cannot create {}", out.display()))?;
        }
        let images: Vec<Result<Vec<String>>> = (0..n)
            .into_par_iter()
            .map(|t| {
                let c = &cameras[t];
                let (w, h_px) = (c.width as u32, c.height as u32);
                let main = &exact_run.labels[t][h];
                let files = [
                    format!("labels/{t:06}.png"),
                    format!("labels_geometric/{t:06}.png"),
                    format!("labels_estimated/{t:06}.png"),
                    format!("overlay/{t:06}.png"),
                    format!("errors/{t:06}.png"),
                ];
                image_out::save_png(&image_out::label_image(w, h_px, main)?, out.join(&files[0]))?;
                image_out::save_png(&image_out::label_image(w, h_px, &exact_run.labels[t][0])?, out.join(&files[1]))?;
                image_out::save_png(
                    &image_out::label_image(w, h_px, &estimated_run.labels[t][h])?,
                    out.join(&files[2]),
                )?;
                image_out::save_png(&overlay(c, main), out.join(&files[3]))?;
                image_out::save_png(&error_image(c, main), out.join(&files[4]))?;
                Ok(files.to_vec())
            })
            .collect();
        for f in images {
            written.extend(f?);
        }
    }
    let global = fuse(lc, center, &lidar, &exact, 0..=n - 1, &set, options.ignore_above)?;
    write_grids(&global.trav, out, &mut written)?;
    let global_est = fuse(lc, center, &lidar, &estimated, 0..=n - 1, &set, options.ignore_above)?;
    let p = "traversability_estimated.png".to_string();
    image_out::save_png(&image_out::traversability_image(&global_est.trav.traversability), out.join(&p))?;
    written.push(p);

    let drift_end = distance(&exact[n - 1], &estimated[n - 1]);
    let path_length: f64 = exact.windows(2).map(|w| distance(&w[0], &w[1])).sum();
    let head = exact_run.iou[h];
    let runs = |r: &PoseRun| -> Value {
        let m: serde_json::Map<String, Value> =
            SemanticFilter::ALL.iter().map(|f| (f.key().to_string(), iou_json(&r.iou[f.index()]))).collect();
        Value::Object(m)
    };
    let per_frame: Vec<Value> = exact_run
        .per_frame
        .iter()
        .zip(&estimated_run.per_frame)
        .enumerate()
        .map(|(t, (e, s))| {
            let m = |r: &[TraversabilityIou; 3]| -> Value {
                let o: serde_json::Map<String, Value> =
                    SemanticFilter::ALL.iter().map(|f| (f.key().to_string(), json!(r[f.index()].mean_iou()))).collect();
                Value::Object(o)
            };
            json!({"frame": t, "exact": m(e), "estimated": m(s)})
        })
        .collect();
    Ok(json!({
        "dataset": format!("synthetic world, {n} frames"),
        "protocol": "camera frames: generated labels vs exact truth_traversable, pixels known in both, pooled",
        "headline": format!("exact poses, {}", options.filter.describe()),
        "untraversable_iou": head.untraversable_iou(),
        "traversable_iou": head.traversable_iou(),
        "mean_iou": head.mean_iou(),
        "labelled_share": labelled_share(&cameras, &exact_run, h),
        "map": match options.window {
            Some(l) if options.before == 0 => format!("frames t..t+{l}"),
            Some(l) => format!("frames t-{}..t+{l}", options.before),
            None => "global (all frames)".to_string(),
        },
        "ignore_above_m": options.ignore_above,
        "exact": runs(&exact_run),
        "estimated": runs(&estimated_run),
        "network_only": iou_json(&network),
        "drift": {
            "seed": options.drift.seed,
            "translation_per_m": options.drift.translation_per_m,
            "yaw_per_m": options.drift.yaw_per_m,
            "tilt_per_m": options.drift.tilt_per_m,
            "path_length_m": path_length,
            "final_position_error_m": drift_end,
            "max_position_error_m": exact.iter().zip(&estimated).map(|(a, b)| distance(a, b)).fold(0.0, f64::max),
        },
        "errors_by_class": by_class,
        "per_frame_mean_iou": per_frame,
        "files": written,
    }))
}

/// Share of the pixels with known truth that got a label (0 or 1).
fn labelled_share(cameras: &[CameraFrame], run: &PoseRun, k: usize) -> f64 {
    let (mut known, mut labelled) = (0u64, 0u64);
    for (c, l) in cameras.iter().zip(&run.labels) {
        for (&t, &p) in c.truth_traversable.iter().zip(&l[k]) {
            if t <= 1 {
                known += 1;
                labelled += u64::from(p <= 1);
            }
        }
    }
    if known == 0 {
        0.0
    } else {
        labelled as f64 / known as f64
    }
}

/// Per true class: pixels with known truth, labelled traversable / untraversable / unknown,
/// and how many of them are truly traversable.
fn errors_by_class(cameras: &[CameraFrame], run: &PoseRun, k: usize) -> Value {
    let set = mlmap_datasets::synthetic::label_set();
    let mut counts = std::collections::BTreeMap::<u8, [u64; 5]>::new();
    for (c, l) in cameras.iter().zip(&run.labels) {
        let labels = &l[k];
        for ((&class, &truth), &label) in c.truth_class.iter().zip(&c.truth_traversable).zip(labels) {
            if truth > 1 {
                continue;
            }
            let e = counts.entry(class).or_default();
            e[0] += 1;
            match label {
                TRAVERSABLE => e[1] += 1,
                UNTRAVERSABLE => e[2] += 1,
                _ => e[3] += 1,
            }
            if truth == 1 {
                e[4] += 1;
            }
        }
    }
    let mut wrong = std::collections::BTreeMap::<u8, [u64; 2]>::new();
    for (c, l) in cameras.iter().zip(&run.labels) {
        let labels = &l[k];
        for ((&class, &truth), &label) in c.truth_class.iter().zip(&c.truth_traversable).zip(labels) {
            let w = wrong.entry(class).or_default();
            match (truth, label) {
                (0, TRAVERSABLE) => w[0] += 1,
                (1, UNTRAVERSABLE) => w[1] += 1,
                _ => {}
            }
        }
    }
    Value::Array(
        counts
            .iter()
            .map(|(&class, e)| {
                let w = wrong.get(&class).copied().unwrap_or_default();
                json!({
                    "class": class,
                    "name": set.name(class as u32).unwrap_or("?"),
                    "pixels": e[0],
                    "truly_traversable": e[4],
                    "labelled_traversable": e[1],
                    "labelled_untraversable": e[2],
                    "unknown": e[3],
                    "false_traversable": w[0],
                    "false_untraversable": w[1],
                })
            })
            .collect(),
    )
}

fn write_grids(trav: &TraversabilityMap, out: &Path, written: &mut Vec<String>) -> Result<()> {
    let e = "elevation.png".to_string();
    image_out::save_png(&image_out::elevation_image(&trav.elevation, None), out.join(&e))?;
    let t = "traversability.png".to_string();
    image_out::save_png(&image_out::traversability_image(&trav.traversability), out.join(&t))?;
    let b = "traversable.png".to_string();
    image_out::save_png(&image_out::traversability_image(&binary_grid(trav)), out.join(&b))?;
    written.extend([e, t, b]);
    Ok(())
}

/// The thresholded grid: 1 traversable, 0 untraversable, NaN unknown.
fn binary_grid(trav: &TraversabilityMap) -> GridLayer {
    let values = trav
        .traversability
        .values()
        .iter()
        .map(|&s| {
            if s.is_nan() {
                f32::NAN
            } else if s as f64 > trav.threshold {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    GridLayer::from_values(*trav.geometry(), values).expect("same size")
}

/// The RGB image with the labels blended in: green traversable, red untraversable.
fn overlay(c: &CameraFrame, labels: &[u8]) -> RgbImage {
    RgbImage::from_fn(c.width as u32, c.height as u32, |u, v| {
        let i = v as usize * c.width + u as usize;
        let rgb = [c.rgb[3 * i], c.rgb[3 * i + 1], c.rgb[3 * i + 2]];
        let tint = match labels[i] {
            TRAVERSABLE => Some([0u8, 255, 0]),
            UNTRAVERSABLE => Some([255, 0, 0]),
            _ => None,
        };
        match tint {
            Some(t) => Rgb([0, 1, 2].map(|k| ((rgb[k] as u16 + t[k] as u16) / 2) as u8)),
            None => Rgb(rgb),
        }
    })
}

/// Errors against the truth: correct pixels dimmed green / red, false
/// "traversable" yellow, false "untraversable" magenta, unknown label where
/// the truth is known blue, no truth black.
fn error_image(c: &CameraFrame, labels: &[u8]) -> RgbImage {
    RgbImage::from_fn(c.width as u32, c.height as u32, |u, v| {
        let i = v as usize * c.width + u as usize;
        match (labels[i], c.truth_traversable[i]) {
            (TRAVERSABLE, 1) => Rgb([0, 110, 0]),
            (UNTRAVERSABLE, 0) => Rgb([110, 0, 0]),
            (TRAVERSABLE, 0) => Rgb([255, 255, 0]),
            (UNTRAVERSABLE, 1) => Rgb([255, 0, 255]),
            (UNKNOWN, 0 | 1) => Rgb([0, 0, 160]),
            _ => Rgb([0, 0, 0]),
        }
    })
}

/// The bird's-eye traversability of labelled points: per cell `[traversable, other]` counts.
fn bev_counts(geometry: &GridGeometry, points: &[[f32; 3]], labels: &[u32], set: &LabelSet, counts: &mut [[u32; 2]]) {
    for (p, &l) in points.iter().zip(labels) {
        if l == 0 {
            continue;
        }
        if let Some(i) = geometry.index_of(p[0] as f64, p[1] as f64) {
            counts[i][usize::from(!set.is_traversable(l))] += 1;
        }
    }
}

/// Majority rule: 1 when most labelled points are traversable, 0 otherwise, 255 without points.
fn majority(counts: &[[u32; 2]]) -> Vec<u8> {
    counts
        .iter()
        .map(|c| {
            if c[0] + c[1] == 0 {
                UNKNOWN
            } else if c[0] > c[1] {
                TRAVERSABLE
            } else {
                UNTRAVERSABLE
            }
        })
        .collect()
}

fn label_layer(geometry: &GridGeometry, labels: &[u8]) -> GridLayer {
    let values = labels.iter().map(|&l| if l <= 1 { l as f32 } else { f32::NAN }).collect();
    GridLayer::from_values(*geometry, values).expect("same size")
}

/// KITTI poses live in the first camera's frame (x right, y down, z forward);
/// the elevation map needs z up: `(x, y, z)_up = (z, −x, −y)_camera`.
const KITTI_Z_UP: Transform = Transform { m: [[0.0, 0.0, 1.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0]] };

fn run_kitti(cfg: &RawConfig, lc: &LabelingConfig, out: &Path) -> Result<Value> {
    let source = dataset::open(cfg)?;
    let n = source.len();
    if n == 0 {
        bail!("{} has no scans", source.describe());
    }
    let set = dataset::label_set(cfg)?.unwrap_or_else(LabelSet::semantickitti);
    let scans: Vec<mlmap_core::Scan> = (0..n).map(|i| source.scan(i)).collect::<Result<_, _>>()?;
    let center = {
        let s = scans.iter().map(|s| KITTI_Z_UP.apply(s.origin)).fold([0.0, 0.0], |a, o| [a[0] + o[0], a[1] + o[1]]);
        [s[0] / n as f64, s[1] / n as f64]
    };
    let mut map = new_map(lc, center)?;
    let map_points: Vec<Vec<[f32; 3]>> = scans
        .par_iter()
        .map(|s| s.points.iter().map(|&p| KITTI_Z_UP.compose(&s.to_map).apply_f32(p)).collect())
        .collect();
    for (s, p) in scans.iter().zip(&map_points) {
        map.integrate_points(p, KITTI_Z_UP.apply(s.origin));
    }
    let trav = compute_traversability(&map.elevation_layer(), &lc.traversability)?;
    let geometry = *trav.geometry();
    let predicted: Vec<u8> = binary_grid(&trav)
        .values()
        .iter()
        .map(|&v| {
            if v.is_nan() {
                UNKNOWN
            } else if v > 0.5 {
                TRAVERSABLE
            } else {
                UNTRAVERSABLE
            }
        })
        .collect();

    let mut gt_counts = vec![[0u32; 2]; geometry.len()];
    let mut net_counts = vec![[0u32; 2]; geometry.len()];
    let mut have_gt = true;
    for (i, (s, p)) in scans.iter().zip(&map_points).enumerate() {
        match source.ground_truth(i) {
            Ok(Some(gt)) => bev_counts(&geometry, p, &gt, &set, &mut gt_counts),
            Ok(None) | Err(_) => have_gt = false,
        }
        if let Some(l) = &s.labels {
            bev_counts(&geometry, p, l, &set, &mut net_counts);
        }
    }
    let mut written = Vec::new();
    write_grids(&trav, out, &mut written)?;
    let mut v = json!({
        "dataset": source.describe(),
        "protocol": "bird's-eye grid: geometric traversability vs majority of GT-labelled points per cell; \
                     cells unknown in either ignored",
        "scans": n,
        "resolution": geometry.resolution(),
        "known_cells": trav.elevation.known_count(),
        "images": "none (the sequence folder has no image_2): no projection",
    });
    if have_gt {
        let gt = majority(&gt_counts);
        let mut iou = TraversabilityIou::new();
        iou.add_frame(&predicted, &gt)?;
        let mut net = TraversabilityIou::new();
        net.add_frame(&majority(&net_counts), &gt)?;
        let p = "gt_traversability.png".to_string();
        image_out::save_png(&image_out::traversability_image(&label_layer(&geometry, &gt)), out.join(&p))?;
        written.push(p);
        v["untraversable_iou"] = json!(iou.untraversable_iou());
        v["traversable_iou"] = json!(iou.traversable_iou());
        v["mean_iou"] = json!(iou.mean_iou());
        v["geometric"] = iou_json(&iou);
        v["network_bev"] = iou_json(&net);
        v["gt_cells"] = json!(gt.iter().filter(|&&g| g <= 1).count());
    }
    v["files"] = json!(written);
    Ok(v)
}

/// TartanAir's NED world (z down) → the z-up frame of the elevation map: `(x, −y, −z)`.
const NED_TO_Z_UP: Transform = Transform { m: [[1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0]] };

/// TartanAir folder (`format: tartanair`, `dir`, optional `fx fy cx cy`): one global
/// elevation map from every frame's depth points, the TartanAir config, labels projected
/// into every frame; scored only when the folder has a traversability channel.
fn run_tartanair(cfg: &RawConfig, lc: &LabelingConfig, options: &LabelOptions, out: &Path) -> Result<Value> {
    use mlmap_datasets::{TartanAir, TartanAirOptions};
    let dir = cfg.path("dir").ok_or_else(|| anyhow!("a TartanAir dataset needs `dir`"))?;
    let d = TartanAirOptions::default();
    let ta_options = TartanAirOptions {
        fx: cfg.f64_or("fx", d.fx),
        fy: cfg.f64_or("fy", d.fy),
        cx: cfg.f64_or("cx", d.cx),
        cy: cfg.f64_or("cy", d.cy),
        traversability_folder: cfg.get("traversability_img_folder").and_then(|v| v.as_str()).map(str::to_string),
        ..d
    };
    let intrinsics = CameraIntrinsics { fx: ta_options.fx, fy: ta_options.fy, cx: ta_options.cx, cy: ta_options.cy };
    let ta = TartanAir::open(&dir, ta_options)?;
    let n = ta.len();
    if n == 0 {
        bail!("{} has no frames", ta.describe());
    }
    let frames: Vec<mlmap_datasets::TartanFrame> = (0..n).map(|i| ta.frame(i)).collect::<Result<_, _>>()?;
    let poses: Vec<Transform> = frames.iter().map(|f| NED_TO_Z_UP.compose(&f.camera_to_world)).collect();
    let center = {
        let s = poses.iter().fold([0.0, 0.0], |a, p| [a[0] + p.translation()[0], a[1] + p.translation()[1]]);
        [s[0] / n as f64, s[1] / n as f64]
    };
    let mut map = new_map(lc, center)?;
    for (i, pose) in poses.iter().enumerate() {
        let scan = ta.scan(i)?;
        let ceiling = options.ignore_above.map_or(f32::INFINITY, |h| (pose.translation()[2] + h) as f32);
        let points: Vec<[f32; 3]> =
            scan.points.iter().map(|&p| pose.apply_f32(p)).filter(|p| p[2] <= ceiling).collect();
        map.integrate_points(&points, pose.translation());
    }
    let trav = compute_traversability(&map.elevation_layer(), &lc.traversability)?;
    let mut written = Vec::new();
    write_grids(&trav, out, &mut written)?;
    let mut iou = TraversabilityIou::new();
    let mut scored = false;
    if options.frame_images {
        std::fs::create_dir_all(out.join("labels")).with_context(|| format!("cannot create {}", out.display()))?;
        std::fs::create_dir_all(out.join("overlay")).with_context(|| format!("cannot create {}", out.display()))?;
    }
    for (i, (f, pose)) in frames.iter().zip(&poses).enumerate() {
        let depth = DepthImage::new(f.width, f.height, &f.depth)?;
        let labels = project_traversability(&trav, &depth, &intrinsics, pose, &lc.projection)?;
        if let Some(t) = &f.traversability {
            let truth: Vec<u8> = t.iter().map(|&x| if x.is_nan() { UNKNOWN } else { u8::from(x >= 0.5) }).collect();
            iou.add_frame(&labels, &truth)?;
            scored = true;
        }
        if options.frame_images {
            let (w, h) = (f.width as u32, f.height as u32);
            let files = [format!("labels/{i:06}.png"), format!("overlay/{i:06}.png")];
            image_out::save_png(&image_out::label_image(w, h, &labels)?, out.join(&files[0]))?;
            let overlay = RgbImage::from_fn(w, h, |u, v| {
                let k = (v * w + u) as usize;
                let rgb = [f.rgb[3 * k], f.rgb[3 * k + 1], f.rgb[3 * k + 2]];
                let tint = match labels[k] {
                    TRAVERSABLE => [0u8, 255, 0],
                    UNTRAVERSABLE => [255, 0, 0],
                    _ => return Rgb(rgb),
                };
                Rgb([0, 1, 2].map(|c| ((rgb[c] as u16 + tint[c] as u16) / 2) as u8))
            });
            image_out::save_png(&overlay, out.join(&files[1]))?;
            written.extend(files);
        }
    }
    let mut v = json!({
        "dataset": ta.describe(),
        "protocol": if scored { "camera frames: projected labels vs the folder's traversability images" }
                    else { "no ground truth in the folder: labels only" },
        "frames": n,
        "known_cells": trav.elevation.known_count(),
    });
    if scored {
        v["untraversable_iou"] = json!(iou.untraversable_iou());
        v["traversable_iou"] = json!(iou.traversable_iou());
        v["mean_iou"] = json!(iou.mean_iou());
        v["geometric"] = iou_json(&iou);
    }
    v["files"] = json!(written);
    Ok(v)
}

fn pct(v: &Value) -> String {
    v.as_f64().map_or("  n/a".to_string(), |x| format!("{:5.1}", 100.0 * x))
}

/// Human-readable table of a summary.
pub fn table(v: &Value) -> String {
    let mut s = format!("{}\n{}\n", v["dataset"].as_str().unwrap_or(""), v["protocol"].as_str().unwrap_or(""));
    let row = |name: &str, r: &Value| {
        format!("{name:<46} {} {} {}\n", pct(&r["untraversable_iou"]), pct(&r["traversable_iou"]), pct(&r["mean_iou"]))
    };
    s.push_str(&format!("{:<46} untr.  trav.  mean (IoU %)\n", ""));
    if v.get("exact").is_some() {
        for poses in ["exact", "estimated"] {
            for f in SemanticFilter::ALL {
                s.push_str(&row(&format!("{poses} poses, {}", f.describe()), &v[poses][f.key()]));
            }
        }
        s.push_str(&row("network alone (reference)", &v["network_only"]));
    } else if v.get("geometric").is_some() {
        s.push_str(&row("elevation-map traversability", &v["geometric"]));
        s.push_str(&row("network labels, same rule (ref.)", &v["network_bev"]));
    } else {
        s.push_str("no ground truth\n");
    }
    s
}

/// Where the files went, for the human-readable output.
pub fn written_to(out: &Path, v: &Value) -> String {
    let n = v["files"].as_array().map_or(0, |a| a.len());
    format!("{n} images and summary.json written to {}\n", PathBuf::from(out).display())
}
