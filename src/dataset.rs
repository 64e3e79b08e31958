//! Opening the dataset a configuration describes.

use mlmap_core::TRAVERSABILITY;
use std::path::{Path, PathBuf};

use crate::error::{config_error, fail, Result};
use mlmap_datasets::kitti_camera::{KittiCamera, KittiCameraOptions};
use mlmap_datasets::rosbag::{BagOptions, RosBagSource};
use mlmap_datasets::{
    CameraSource, DatasetError, LabelSet, PcdSequence, RgbImage, Rgbd, RgbdOptions, ScanSource, SemanticKitti,
    SemanticKittiOptions, TartanAir, TartanAirLayout, TartanAirOptions, WorldTruth,
};
use mlmap_sim::{SyntheticCamera, SyntheticConfig, SyntheticWorld};

use crate::config::RawConfig;

/// The dataset format: the `format` key, else inferred from the folder.
pub fn format(cfg: &RawConfig) -> Result<String> {
    if let Some(f) = cfg.get("format").and_then(|v| v.as_str()) {
        return Ok(f.to_string());
    }
    let dir = cfg.path("dir").ok_or_else(|| config_error!("the dataset has no `format` and no `dir`"))?;
    Ok(if dir.join(cfg.str_or("input_data_prefix", "velodyne/")).is_dir() { "semantickitti" } else { "pcd" }
        .to_string())
}

/// Dataset keys read by some formats only, and those formats.
const FORMAT_KEYS: &[(&[&str], &[&str])] = &[
    (&["prefix"], &["pcd"]),
    (&["input_data_prefix", "input_label_prefix", "gt_label_prefix", "lidar_pose_file"], &["semantickitti"]),
    (&["bag", "cloud_topic", "pose_topic", "pose_tolerance"], &["rosbag"]),
    (&["fx", "fy", "cx", "cy"], &["kitti", "tartanair", "rgbd"]),
    (&["depth_scaling"], &["kitti", "tartanair"]),
    (&["semantic_img_folder", "traversability_img_folder"], &["kitti", "tartanair", "rgbd"]),
    (&["tartanair_layout"], &["tartanair"]),
    (&["synthetic"], &["synthetic"]),
];

/// A warning for each set key that the configured format does not read (a
/// key of another format, left in a copied file): never silently ignored.
pub fn keys_of_other_formats(cfg: &RawConfig) -> Vec<String> {
    let Ok(fmt) = format(cfg) else { return Vec::new() };
    let mut found = Vec::new();
    for (keys, formats) in FORMAT_KEYS.iter().filter(|(_, formats)| !formats.contains(&fmt.as_str())) {
        for k in keys.iter().filter(|k| cfg.has(k)) {
            found.push(format!(
                "`{k}` is read by format {} only; this dataset is `{fmt}`, so it is not used",
                formats.join(", ")
            ));
        }
    }
    found
}

/// The configured label set: `label_set` (a built-in name or a file), else the format's own.
pub fn label_set(cfg: &RawConfig) -> Result<Option<LabelSet>> {
    match cfg.get("label_set").and_then(|v| v.as_str()) {
        Some(name) if name == "synthetic" || LabelSet::builtin(name).is_some() => Ok(Some(label_set_named(cfg, name)?)),
        Some(_) => {
            let p = cfg.path("label_set").expect("string value");
            Ok(Some(LabelSet::from_file(&p)?))
        }
        None if cfg.has("dir") && format(cfg).ok().as_deref() == Some("semantickitti") => {
            Ok(Some(LabelSet::semantickitti()))
        }
        None => Ok(None),
    }
}

/// A label set by built-in name (`semantickitti`, `cityscapes`, `nclt`,
/// `tartanair`, `synthetic`) or by file (relative to the configuration file
/// that named it, or to the working directory).
pub fn label_set_named(cfg: &RawConfig, name: &str) -> Result<LabelSet> {
    if name == "synthetic" {
        return Ok(mlmap_sim::label_set());
    }
    if let Some(set) = LabelSet::builtin(name) {
        return Ok(set);
    }
    let from_cfg = cfg.path("label_set").filter(|p| p.ends_with(name));
    let path = [from_cfg, Some(PathBuf::from(name))].into_iter().flatten().find(|p| p.is_file()).ok_or_else(|| {
        config_error!(
            "label set `{name}` not found: not a built-in ({}, synthetic) nor a file",
            LabelSet::builtin_names().join(", ")
        )
    })?;
    Ok(LabelSet::from_file(&path)?)
}

fn folder(cfg: &RawConfig, key: &str, default: &str) -> String {
    cfg.str_or(key, default).trim_end_matches('/').to_string()
}

/// The label folder a SemanticKITTI sequence's scans take their labels from:
/// `input_label_prefix` if set (`none` or empty: none, a plain LiDAR sequence
/// for label-free layers such as occupancy), else `predictions/` where the
/// sequence has one, else none (KITTI odometry without SemanticKITTI's labels;
/// a layer that needs labels then refuses the first scan, saying so).
fn input_label_folder(cfg: &RawConfig, dir: &Path) -> Option<String> {
    if !cfg.has("input_label_prefix") {
        return dir.join("predictions").is_dir().then(|| "predictions".to_string());
    }
    let prefix = folder(cfg, "input_label_prefix", "");
    (!prefix.is_empty() && prefix != "none").then_some(prefix)
}

fn dir(cfg: &RawConfig) -> Result<PathBuf> {
    let d = cfg.path("dir").ok_or_else(|| config_error!("the dataset needs `dir` (the data folder)"))?;
    if !d.is_dir() {
        fail!("dataset folder {} does not exist", d.display());
    }
    Ok(d)
}

fn scan_num(cfg: &RawConfig) -> Result<Option<usize>> {
    match cfg.get("scan_num") {
        None => Ok(None),
        Some(v) => {
            let n = v.as_i64().unwrap_or(-1);
            if n < 0 {
                fail!("parameter `scan_num` must be non-negative, got {n}");
            }
            Ok(Some(n as usize))
        }
    }
}

/// A source whose scans get a traversability channel from their labels:
/// 1 for the label set's traversable classes, 0 for the others, none (NaN)
/// for class 0 (unlabelled).
struct TraversabilityFromLabels {
    inner: Box<dyn ScanSource>,
    set: LabelSet,
}

impl TraversabilityFromLabels {
    fn derive(&self, labels: &[u32]) -> Vec<f32> {
        labels
            .iter()
            .map(|&l| {
                if l == 0 {
                    f32::NAN
                } else if self.set.is_traversable(l) {
                    1.0
                } else {
                    0.0
                }
            })
            .collect()
    }
}

impl ScanSource for TraversabilityFromLabels {
    fn len(&self) -> usize {
        self.inner.len()
    }

    fn scan(&self, i: usize) -> Result<mlmap_core::Scan, mlmap_datasets::DatasetError> {
        let mut scan = self.inner.scan(i)?;
        scan.set_field(TRAVERSABILITY, scan.labels.as_deref().map(|l| self.derive(l)));
        Ok(scan)
    }

    fn ground_truth(&self, i: usize) -> Result<Option<Vec<u32>>, mlmap_datasets::DatasetError> {
        self.inner.ground_truth(i)
    }

    fn rgb(&self, i: usize) -> Result<Option<RgbImage>, DatasetError> {
        self.inner.rgb(i)
    }

    fn describe(&self) -> String {
        format!("{} (traversability from labels, {} classes)", self.inner.describe(), self.set.name)
    }
}

/// Ground-truth traversability of a class under a label set: `Some(1/0)`, `None` for class 0.
pub fn traversability_of_class(set: &LabelSet, class: u32) -> Option<u8> {
    (class != 0).then(|| u8::from(set.is_traversable(class)))
}

/// The synthetic world of a configuration (`synthetic:` section; `scan_num` overrides its `scans`).
pub fn synthetic_world(cfg: &RawConfig) -> Result<SyntheticWorld> {
    let mut c: SyntheticConfig = cfg.structured("synthetic")?.unwrap_or_default();
    if let Some(n) = scan_num(cfg)? {
        c.scans = n;
    }
    Ok(SyntheticWorld::generate(&c)?)
}

/// The dense ground truth of the configured world, where it has one (the synthetic world).
pub fn world_truth(cfg: &RawConfig) -> Result<Option<Box<dyn WorldTruth>>> {
    Ok(match format(cfg)?.as_str() {
        "synthetic" => Some(Box::new(synthetic_world(cfg)?)),
        _ => None,
    })
}

fn stride(cfg: &RawConfig) -> Result<usize> {
    let n = cfg.i64_or("stride", 1);
    if n < 1 {
        fail!("parameter `stride` must be at least 1, got {n}");
    }
    Ok(n as usize)
}

/// The label-folder keys of camera datasets (`None`: not configured).
fn label_folder(cfg: &RawConfig, key: &str) -> Option<String> {
    cfg.get(key).and_then(|v| v.as_str()).map(|s| s.trim_end_matches('/').to_string())
}

/// The TartanAir layout: `tartanair_layout: original | raw`, else (`auto`, the default)
/// what `dir` holds ([`TartanAirLayout::detect`]: 16-bit depth PNGs mean the original's).
pub fn tartanair_layout(cfg: &RawConfig) -> Result<TartanAirLayout> {
    match cfg.str_or("tartanair_layout", "auto") {
        "auto" => Ok(TartanAirLayout::detect(&dir(cfg)?)),
        other => other.parse().map_err(|e: String| config_error!("parameter `tartanair_layout`: {e}, or auto")),
    }
}

/// How to read the configured TartanAir folder: its layout, the intrinsics (`fx fy cx cy`, else
/// TartanAir's), `depth_scaling`, `scan_num` and the label folders (`semantic_img_folder`,
/// `traversability_img_folder`; the original layout defaults to the original's `seg_left/` and
/// `traversability_gt/`, the raw one to none). Depth range and stride at the layout's defaults.
pub fn tartanair_camera(cfg: &RawConfig) -> Result<TartanAirOptions> {
    let d = match tartanair_layout(cfg)? {
        TartanAirLayout::Raw => TartanAirOptions::default(),
        TartanAirLayout::Original => TartanAirOptions::original(),
    };
    let folder = |key: &str, default: &Option<String>| label_folder(cfg, key).or_else(|| default.clone());
    Ok(TartanAirOptions {
        fx: cfg.f64_or("fx", d.fx),
        fy: cfg.f64_or("fy", d.fy),
        cx: cfg.f64_or("cx", d.cx),
        cy: cfg.f64_or("cy", d.cy),
        depth_scaling: cfg.f64_or("depth_scaling", d.depth_scaling),
        scan_num: scan_num(cfg)?,
        semantic_folder: folder("semantic_img_folder", &d.semantic_folder),
        traversability_folder: folder("traversability_img_folder", &d.traversability_folder),
        ..d
    })
}

/// Opens a camera dataset (`tartanair`, `rgbd`, the `synthetic` world's camera); `None` for other formats.
pub fn open_camera(cfg: &RawConfig) -> Result<Option<Box<dyn CameraSource>>> {
    let fmt = format(cfg)?;
    Ok(match fmt.as_str() {
        "tartanair" => {
            let camera = tartanair_camera(cfg)?;
            let max_depth = match camera.layout {
                // As the original: the reader keeps every depth, the map applies `max_range`.
                TartanAirLayout::Original => camera.max_depth,
                TartanAirLayout::Raw => match cfg.f64_or("max_range", camera.max_depth as f64) {
                    r if r < 0.0 => f32::INFINITY,
                    r => r as f32,
                },
            };
            let options = TartanAirOptions { max_depth, stride: stride(cfg)?, ..camera };
            Some(Box::new(TartanAir::open(dir(cfg)?, options)?))
        }
        "rgbd" => {
            let intrinsic = |k: &str| {
                cfg.get(k)
                    .and_then(|v| v.as_f64())
                    .ok_or_else(|| config_error!("`format: rgbd` needs the intrinsics `{k}`"))
            };
            let max_range = cfg.f64_or("max_range", -1.0);
            let options = RgbdOptions {
                fx: intrinsic("fx")?,
                fy: intrinsic("fy")?,
                cx: intrinsic("cx")?,
                cy: intrinsic("cy")?,
                max_depth: if max_range > 0.0 { max_range as f32 } else { f32::INFINITY },
                stride: stride(cfg)?,
                semantic_folder: label_folder(cfg, "semantic_img_folder"),
                traversability_folder: label_folder(cfg, "traversability_img_folder"),
            };
            Some(Box::new(Rgbd::open(dir(cfg)?, options)?))
        }
        "synthetic" => Some(Box::new(SyntheticCamera::new(synthetic_world(cfg)?, stride(cfg)?))),
        _ => None,
    })
}

/// Opens the configured scans. With `model`, a camera dataset's frames are
/// labelled by the network (`segmented`, with the `frontend` feature); for the
/// synthetic world that means its camera instead of its LiDAR.
pub fn open(cfg: &RawConfig) -> Result<Box<dyn ScanSource>> {
    let source = match cfg.path("model") {
        Some(model) => {
            let camera = open_camera(cfg)?.ok_or_else(|| {
                config_error!(
                    "`model` labels camera frames, but format `{}` has none (use tartanair, rgbd or synthetic)",
                    format(cfg).unwrap_or_default()
                )
            })?;
            segmented(camera, &model, cfg)?
        }
        None => open_plain(cfg)?,
    };
    if cfg.get("traversability_from_labels").and_then(|v| v.as_bool()) == Some(true) {
        let set = label_set(cfg)?.ok_or_else(|| config_error!("`traversability_from_labels` needs a `label_set`"))?;
        return Ok(Box::new(TraversabilityFromLabels { inner: source, set }));
    }
    Ok(source)
}

#[cfg(feature = "frontend")]
fn segmented(camera: Box<dyn CameraSource>, model: &Path, cfg: &RawConfig) -> Result<Box<dyn ScanSource>> {
    let threads = cfg.i64_or("model_threads", 0).max(0) as usize;
    Ok(Box::new(crate::segmented::SegmentedSource::new(camera, model, threads)?))
}

#[cfg(not(feature = "frontend"))]
fn segmented(_: Box<dyn CameraSource>, model: &Path, _: &RawConfig) -> Result<Box<dyn ScanSource>> {
    fail!("`model: {}`: this build of mlmap has no camera front end (the `frontend` feature)", model.display())
}

fn open_plain(cfg: &RawConfig) -> Result<Box<dyn ScanSource>> {
    let fmt = format(cfg)?;
    if cfg.has("evaluation_map") && fmt != "semantickitti" {
        fail!("parameter `evaluation_map` reads SemanticKITTI ground truth; format `{fmt}` has no raw label ids");
    }
    Ok(match fmt.as_str() {
        "pcd" => {
            let d = dir(cfg)?;
            let prefix = match cfg.get("prefix").and_then(|v| v.as_str()) {
                Some(p) => p.to_string(),
                None => d.file_name().and_then(|n| n.to_str()).unwrap_or("").to_string(),
            };
            match scan_num(cfg)? {
                Some(n) => Box::new(PcdSequence::new(d, prefix, n)),
                None => Box::new(PcdSequence::discover(d, prefix)),
            }
        }
        "semantickitti" => {
            let d = dir(cfg)?;
            let set = label_set(cfg)?.unwrap_or_else(LabelSet::semantickitti);
            let ground_truth_label_set = match cfg.get("evaluation_map").and_then(|v| v.as_str()) {
                Some(name) => {
                    Some(set.for_evaluation(name).map_err(|e| config_error!("parameter `evaluation_map`: {e}"))?)
                }
                None => None,
            };
            let options = SemanticKittiOptions {
                input_labels: input_label_folder(cfg, &d),
                ground_truth_labels: Some(folder(cfg, "gt_label_prefix", "labels")),
                scan_num: scan_num(cfg)?,
                ground_truth_label_set,
                label_set: set,
                points_folder: folder(cfg, "input_data_prefix", "velodyne"),
                poses_file: cfg.str_or("lidar_pose_file", "poses.txt").to_string(),
            };
            Box::new(SemanticKitti::open(d, options)?)
        }
        "synthetic" => Box::new(synthetic_world(cfg)?),
        "tartanair" | "rgbd" => {
            let camera = open_camera(cfg)?.expect("a camera format");
            Box::new(CameraScans(camera))
        }
        "kitti" => {
            let d = KittiCameraOptions::default();
            let folder = |k: &str, default: String| label_folder(cfg, k).unwrap_or(default);
            let options = KittiCameraOptions {
                fx: cfg.f64_or("fx", d.fx),
                fy: cfg.f64_or("fy", d.fy),
                cx: cfg.f64_or("cx", d.cx),
                cy: cfg.f64_or("cy", d.cy),
                depth_scaling: cfg.f64_or("depth_scaling", d.depth_scaling),
                scan_num: scan_num(cfg)?,
                semantic_folder: folder("semantic_img_folder", d.semantic_folder),
                traversability_folder: folder("traversability_img_folder", d.traversability_folder),
            };
            Box::new(KittiCamera::open(dir(cfg)?, options)?)
        }
        "rosbag" => {
            let bag = cfg.path("bag").ok_or_else(|| config_error!("`format: rosbag` needs `bag` (the .bag file)"))?;
            let topic = |k: &str| cfg.get(k).and_then(|v| v.as_str()).map(String::from);
            let options = BagOptions {
                cloud_topic: topic("cloud_topic"),
                pose_topic: topic("pose_topic"),
                pose_tolerance: cfg.f64_or("pose_tolerance", 0.2),
                scan_num: scan_num(cfg)?,
                scalar_fields: cfg.structured::<Vec<String>>("scalar_fields")?.unwrap_or_default(),
            };
            Box::new(RosBagSource::open(bag, options)?)
        }
        other => {
            fail!("unknown dataset format `{other}` (known: pcd, semantickitti, kitti, synthetic, tartanair, rgbd, rosbag)")
        }
    })
}

/// A camera dataset used as a plain scan source (its own label channels).
struct CameraScans(Box<dyn CameraSource>);

impl ScanSource for CameraScans {
    fn len(&self) -> usize {
        self.0.len()
    }

    fn scan(&self, i: usize) -> Result<mlmap_core::Scan, mlmap_datasets::DatasetError> {
        self.0.scan(i)
    }

    fn ground_truth(&self, i: usize) -> Result<Option<Vec<u32>>, mlmap_datasets::DatasetError> {
        self.0.ground_truth(i)
    }

    fn rgb(&self, i: usize) -> Result<Option<RgbImage>, DatasetError> {
        self.0.rgb(i)
    }

    fn describe(&self) -> String {
        self.0.describe()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2×1 trajectory in the original layout: pose lines 0..=3, frames 2 and 3,
    /// the original's default label folders.
    fn original_trajectory(dir: &Path) {
        std::fs::write(dir.join("pose_left.txt"), "0 0 0 0 0 0 1\n".repeat(4)).unwrap();
        for sub in ["depth_left", "image_left", "seg_left", "traversability_gt"] {
            std::fs::create_dir(dir.join(sub)).unwrap();
        }
        for id in [2, 3] {
            let name = |folder: &str, suffix: &str| dir.join(folder).join(format!("{id:06}{suffix}.png"));
            image::ImageBuffer::<image::Luma<u16>, _>::from_raw(2, 1, vec![4000u16, 4000])
                .unwrap()
                .save(name("depth_left", "_left_depth"))
                .unwrap();
            image::GrayImage::from_raw(2, 1, vec![3, 8]).unwrap().save(name("seg_left", "_left")).unwrap();
            image::GrayImage::from_raw(2, 1, vec![1, 0]).unwrap().save(name("traversability_gt", "_left")).unwrap();
            image::RgbImage::from_pixel(2, 1, image::Rgb([id, 20, 30])).save(name("image_left", "_left")).unwrap();
        }
    }

    fn config(dir: &Path, extra: &str) -> RawConfig {
        let mut cfg = RawConfig::default();
        cfg.load_str(&format!("format: tartanair\ndir: {}\nmax_range: 15\n{extra}", dir.display()), "test").unwrap();
        cfg
    }

    #[test]
    fn tartanair_layout_is_detected_and_rgb_passes_the_wrappers() {
        let tmp = tempfile::tempdir().unwrap();
        original_trajectory(tmp.path());
        let cfg = config(tmp.path(), "depth_scaling: 2000\n");
        let options = tartanair_camera(&cfg).unwrap();
        assert_eq!(options.layout, TartanAirLayout::Original);
        assert_eq!(options.semantic_folder.as_deref(), Some("seg_left"));
        let camera = open_camera(&cfg).unwrap().unwrap();
        assert_eq!(camera.max_depth(), f32::INFINITY, "max_range is the map's, as in the original");
        let scans = open(&cfg).unwrap();
        assert_eq!(scans.len(), 2);
        let scan = scans.scan(0).unwrap();
        assert_eq!(scan.labels, Some(vec![4]), "value 3 + 1; value 8 dropped");
        assert_eq!(scan.points[0][2], 2.0, "4000 / depth_scaling");
        assert_eq!(scans.rgb(1).unwrap().unwrap().rgb, vec![3, 20, 30, 3, 20, 30]);

        let derived = open(&config(tmp.path(), "traversability_from_labels: true\nlabel_set: tartanair\n")).unwrap();
        assert_eq!(derived.rgb(0).unwrap().unwrap().rgb[0], 2);
        assert_eq!(derived.scan(0).unwrap().points[0][2], 4.0, "code default depth_scaling 1000");
    }

    /// A KITTI odometry sequence of two scans without SemanticKITTI's label folders.
    fn kitti_odometry(dir: &Path) -> RawConfig {
        let identity = "1 0 0 0 0 1 0 0 0 0 1 0";
        std::fs::write(dir.join("calib.txt"), format!("Tr: {identity}\n")).unwrap();
        std::fs::write(dir.join("poses.txt"), format!("{identity}\n{identity}\n")).unwrap();
        std::fs::create_dir(dir.join("velodyne")).unwrap();
        for i in 0..2 {
            let points: Vec<u8> =
                (0..50).flat_map(|k| [2.0 + k as f32 * 0.1, 1.0, 0.5, 0.3]).flat_map(f32::to_le_bytes).collect();
            std::fs::write(dir.join(format!("velodyne/{i:06}.bin")), points).unwrap();
        }
        let mut cfg = RawConfig::default();
        cfg.load_str(&format!("format: semantickitti\ndir: {}\nnum_class: 20\n", dir.display()), "test").unwrap();
        cfg
    }

    #[test]
    fn a_lidar_sequence_without_labels_maps_label_free_layers() {
        let tmp = tempfile::tempdir().unwrap();
        let mut cfg = kitti_odometry(tmp.path());
        let scans = open(&cfg).unwrap();
        assert!(scans.describe().contains("input labels none"), "{}", scans.describe());
        let scan = scans.scan(0).unwrap();
        assert!(scan.labels.is_none());
        // The default layer (semantic) needs labels and says so; occupancy maps the scans.
        let err = format!("{:#}", crate::setup::new_map(&cfg).unwrap().insert(&scan).unwrap_err());
        assert!(err.contains("label"), "{err}");
        cfg.load_str("layers:\n  - type: occupancy\n", "occupancy").unwrap();
        let mut map = crate::setup::new_map(&cfg).unwrap();
        map.insert(&scan).unwrap();
        assert!(map.summary().cells > 0);

        // With a predictions/ folder its labels are read, unless input_label_prefix is null.
        std::fs::create_dir(tmp.path().join("predictions")).unwrap();
        for i in 0..2 {
            std::fs::write(tmp.path().join(format!("predictions/{i:06}.label")), [40u32.to_le_bytes(); 50].concat())
                .unwrap();
        }
        assert!(open(&cfg).unwrap().scan(0).unwrap().labels.is_some());
        cfg.set("input_label_prefix=none").unwrap();
        assert!(open(&cfg).unwrap().scan(0).unwrap().labels.is_none());
        cfg.set("input_label_prefix=labels").unwrap();
        let err = format!("{:#}", open(&cfg).unwrap().scan(0).unwrap_err());
        assert!(err.contains("labels/000000.label"), "a named folder that is missing is an error: {err}");
    }

    #[test]
    fn keys_of_another_format_are_warned_about() {
        let tmp = tempfile::tempdir().unwrap();
        let mut cfg = kitti_odometry(tmp.path());
        assert!(keys_of_other_formats(&cfg).is_empty(), "{:?}", keys_of_other_formats(&cfg));
        cfg.set("fx=320").unwrap();
        cfg.set("bag=x.bag").unwrap();
        let w = keys_of_other_formats(&cfg);
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(w
            .iter()
            .any(|m| m.contains("`fx`") && m.contains("kitti, tartanair, rgbd") && m.contains("`semantickitti`")));
        assert!(crate::setup::warnings(&cfg).iter().any(|m| m.contains("`bag`")), "printed before any work");
    }

    #[test]
    fn the_point_folder_and_pose_file_keys_are_honoured() {
        let tmp = tempfile::tempdir().unwrap();
        let mut cfg = kitti_odometry(tmp.path());
        std::fs::rename(tmp.path().join("velodyne"), tmp.path().join("scans")).unwrap();
        std::fs::rename(tmp.path().join("poses.txt"), tmp.path().join("trajectory.txt")).unwrap();
        let err = format!("{:#}", open(&cfg).err().unwrap());
        assert!(err.contains("velodyne") || err.contains("poses.txt"), "{err}");
        cfg.set("input_data_prefix=scans/").unwrap();
        cfg.set("lidar_pose_file=trajectory.txt").unwrap();
        let scans = open(&cfg).unwrap();
        assert_eq!(scans.len(), 2);
        assert_eq!(scans.scan(1).unwrap().len(), 50);
        // A pose file with one line for two scans names that file.
        std::fs::write(tmp.path().join("trajectory.txt"), "1 0 0 0 0 1 0 0 0 0 1 0\n").unwrap();
        let err = format!("{:#}", open(&cfg).err().unwrap());
        assert!(err.contains("trajectory.txt"), "{err}");
    }

    #[test]
    fn tartanair_honours_scan_num_and_refuses_frames_without_poses() {
        let tmp = tempfile::tempdir().unwrap();
        original_trajectory(tmp.path());
        assert_eq!(open(&config(tmp.path(), "scan_num: 2\n")).unwrap().len(), 1, "id 2 only");
        assert_eq!(open(&config(tmp.path(), "tartanair_layout: raw\nscan_num: 1\n")).unwrap().len(), 2);
        let mut cfg = config(tmp.path(), "");
        cfg.set("scan_num=2").unwrap();
        assert_eq!(open(&cfg).unwrap().len(), 1, "--set scan_num=2");

        // Pose lines 0..=2 for frames 2 and 3.
        std::fs::write(tmp.path().join("pose_left.txt"), "0 0 0 0 0 0 1\n".repeat(3)).unwrap();
        let err = format!("{:#}", open(&config(tmp.path(), "")).err().unwrap());
        assert!(err.contains("pose_left.txt") && err.contains("3 pose lines") && err.contains("up to 3"), "{err}");
        assert_eq!(open(&config(tmp.path(), "scan_num: 2\n")).unwrap().len(), 1, "frames with poses still map");
    }

    #[test]
    fn an_explicit_tartanair_layout_wins_and_a_bad_one_is_an_error() {
        let tmp = tempfile::tempdir().unwrap();
        original_trajectory(tmp.path());
        let raw = open(&config(tmp.path(), "tartanair_layout: raw\n")).unwrap();
        assert_eq!(raw.len(), 4, "raw frames start at 0");
        let e = raw.scan(0).unwrap_err().to_string();
        assert!(e.contains("000000_left_depth.npy"), "{e}");
        let e = tartanair_camera(&config(tmp.path(), "tartanair_layout: png\n")).unwrap_err().to_string();
        assert!(e.contains("tartanair_layout") && e.contains("png"), "{e}");
    }
}
