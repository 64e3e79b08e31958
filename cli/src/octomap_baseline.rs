//! The OctoMap baseline (`mlmap octomap`): the dataset's scans mapped with
//! liboctomap's own `insertPointCloud` (ray casting from the scan origin), at the
//! configuration's `resolution` and `max_range`, with OctoMap's sensor model
//! (its defaults unless set).
//!
//! Points are the raw scan in the map frame (no downsampling, no free-space
//! sampling: OctoMap casts its own rays). With `max_range` > 0, points farther
//! than that only clear space up to `max_range`, as OctoMap does.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use mlmap_datasets::ScanSource;
use octomap_bridge::{OcTree, SensorModel};
use serde::Serialize;

use crate::bench::{timing, Timing};
use mlmap::config::RawConfig;

/// Settings of one baseline run.
#[derive(Clone, Copy, Debug)]
pub struct BaselineOptions {
    pub resolution: f64,
    /// `None`: unlimited.
    pub max_range: Option<f64>,
    pub sensor_model: SensorModel,
}

impl BaselineOptions {
    /// `resolution` and `max_range` from the configuration (defaults 0.1 and unlimited),
    /// OctoMap's default sensor model.
    pub fn from_config(cfg: &RawConfig) -> Self {
        let max_range = cfg.f64_or("max_range", -1.0);
        BaselineOptions {
            resolution: cfg.f64_or("resolution", 0.1),
            max_range: (max_range > 0.0).then_some(max_range),
            sensor_model: SensorModel::default(),
        }
    }
}

/// What the baseline did.
#[derive(Clone, Debug, Serialize)]
pub struct BaselineReport {
    pub scans: usize,
    pub points: usize,
    pub resolution: f64,
    pub max_range: Option<f64>,
    pub prob_hit: f64,
    pub prob_miss: f64,
    pub clamping_thres_min: f64,
    pub clamping_thres_max: f64,
    pub occupancy_thres: f64,
    /// Time of `insertPointCloud` per scan (reading the scan not included).
    pub per_scan_ms: Timing,
    pub scan_ms: Vec<f64>,
    pub leaves: usize,
    pub memory_bytes: usize,
}

/// Maps every scan of `source` into a new OcTree.
pub fn map_scans(
    source: &dyn ScanSource,
    options: &BaselineOptions,
    mut on_scan: impl FnMut(usize),
) -> Result<(OcTree, BaselineReport)> {
    let mut tree = OcTree::new(options.resolution)?;
    tree.set_sensor_model(&options.sensor_model)?;
    let mut scan_ms = Vec::with_capacity(source.len());
    let mut points = 0;
    for i in 0..source.len() {
        let scan = source.scan(i).with_context(|| format!("scan {i} of {}", source.describe()))?;
        let cloud = scan.map_points();
        points += cloud.len();
        let t = Instant::now();
        tree.insert_point_cloud(&cloud, scan.origin, options.max_range)
            .with_context(|| format!("OctoMap insertPointCloud, scan {i}"))?;
        scan_ms.push(t.elapsed().as_secs_f64() * 1e3);
        on_scan(i);
    }
    let model = tree.sensor_model();
    let report = BaselineReport {
        scans: scan_ms.len(),
        points,
        resolution: tree.resolution(),
        max_range: options.max_range,
        prob_hit: model.prob_hit,
        prob_miss: model.prob_miss,
        clamping_thres_min: model.clamping_thres_min,
        clamping_thres_max: model.clamping_thres_max,
        occupancy_thres: model.occupancy_thres,
        per_scan_ms: timing(&scan_ms),
        scan_ms,
        leaves: tree.num_leaves(),
        memory_bytes: tree.memory_usage(),
    };
    Ok((tree, report))
}

/// Writes the tree: `.ot` (full log-odds) when the name ends in `.ot`, else `.bt`.
pub fn write_tree(tree: &mut OcTree, out: &Path) -> Result<()> {
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).with_context(|| format!("cannot create {}", parent.display()))?;
    }
    if out.extension().is_some_and(|e| e == "ot") {
        tree.write_ot(out)?;
    } else {
        tree.write_bt(out)?;
    }
    Ok(())
}

/// OctoMap's sensor-model parameters on the command line (unset: OctoMap's defaults).
#[derive(Clone, Debug, Default, clap::Args)]
pub struct SensorModelArgs {
    /// Probability of the voxel a ray ends in (default 0.7).
    #[arg(long)]
    pub prob_hit: Option<f64>,
    /// Probability of each voxel a ray passes (default 0.4).
    #[arg(long)]
    pub prob_miss: Option<f64>,
    /// Lower clamping threshold (default 0.1192).
    #[arg(long)]
    pub clamping_thres_min: Option<f64>,
    /// Upper clamping threshold (default 0.971).
    #[arg(long)]
    pub clamping_thres_max: Option<f64>,
    /// Occupied above this probability (default 0.5).
    #[arg(long)]
    pub occupancy_thres: Option<f64>,
}

impl SensorModelArgs {
    pub fn apply(&self, mut model: SensorModel) -> SensorModel {
        let set = |v: &mut f64, o: Option<f64>| {
            if let Some(x) = o {
                *v = x;
            }
        };
        set(&mut model.prob_hit, self.prob_hit);
        set(&mut model.prob_miss, self.prob_miss);
        set(&mut model.clamping_thres_min, self.clamping_thres_min);
        set(&mut model.clamping_thres_max, self.clamping_thres_max);
        set(&mut model.occupancy_thres, self.occupancy_thres);
        model
    }
}

/// `mlmap octomap`: maps, writes `out`, returns the JSON report and a summary for people.
pub fn run_cli(cfg: &RawConfig, model: &SensorModelArgs, out: &Path) -> Result<(serde_json::Value, String)> {
    let source = mlmap::dataset::open(cfg)?;
    let mut options = BaselineOptions::from_config(cfg);
    options.sensor_model = model.apply(options.sensor_model);
    let bar = crate::progress::bar(source.len() as u64, "octomap");
    let (mut tree, report) = map_scans(source.as_ref(), &options, |_| bar.inc(1))?;
    bar.finish_and_clear();
    write_tree(&mut tree, out)?;
    let mut v = serde_json::to_value(&report)?;
    v["out"] = serde_json::json!(out.display().to_string());
    v["dataset"] = serde_json::json!(source.describe());
    let human = format!(
        "OctoMap insertPointCloud: {} scans, {} points, res {} m, max_range {}\nper scan: mean {:.2} ms  median {:.2}  min {:.2}  max {:.2}\n{} leaves written to {}\n",
        report.scans,
        report.points,
        report.resolution,
        report.max_range.map_or("unlimited".to_string(), |r| format!("{r} m")),
        report.per_scan_ms.mean,
        report.per_scan_ms.median,
        report.per_scan_ms.min,
        report.per_scan_ms.max,
        report.leaves,
        out.display()
    );
    Ok((v, human))
}
