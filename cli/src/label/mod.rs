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
//! reference. Where the sequence has `image_2/`, the grid is also projected into
//! those images through the LiDAR returns (`kitti_images`).
//!
//! Label images are written with the values 0 / 1 / 255 as grey levels.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use image::{Rgb, RgbImage};
use mlmap_core::Transform;
use mlmap_datasets::LabelSet;
use mlmap_labeling::{
    and_with_semantic_traversability, compute_traversability, image_out, project_traversability,
    semantic_traversability, CameraIntrinsics, DepthImage, ElevationMap, GridGeometry, GridLayer, LabelingConfig,
    TraversabilityIou, TraversabilityMap, TRAVERSABLE, UNKNOWN, UNTRAVERSABLE,
};
use mlmap_sim::{CameraFrame, LidarFrame};
use rayon::prelude::*;
use serde_json::{json, Value};

use mlmap::config::{self, RawConfig};
use mlmap::dataset;

mod drift;
mod images;
mod kitti;
mod kitti_images;
mod synthetic;
mod tartanair;

use drift::distance;
pub use drift::{estimated_poses, DriftModel};
use images::{binary_grid, error_image, label_layer, overlay, write_grids};
use kitti::run_kitti;
use synthetic::run_synthetic;
pub use synthetic::SemanticFilter;
use tartanair::run_tartanair;

/// The labelling config of the synthetic world (`config/labeling/synthetic.yaml`).
pub const SYNTHETIC_CONFIG: &str = include_str!("../../../config/labeling/synthetic.yaml");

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
    mlmap_core::atomic::write_bytes_atomic(&path, serde_json::to_string_pretty(&summary)?.as_bytes())?;
    Ok(summary)
}

/// An elevation map with the config's parameters, not robot-centric, centred at `center`.
fn new_map(lc: &LabelingConfig, center: [f64; 2]) -> Result<ElevationMap> {
    let params = mlmap_labeling::ElevationMapParams { robot_centric: false, ..lc.elevation_map.clone() };
    Ok(ElevationMap::new(params, center)?)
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
