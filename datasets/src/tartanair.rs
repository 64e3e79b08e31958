//! TartanAir trajectory folders (one camera, the left one), in two layouts.
//!
//! **Raw** (TartanAir as released): `image_left/NNNNNN_left.png` (RGB),
//! `depth_left/NNNNNN_left_depth.npy` (float32 `(H, W)`, metres, z-depth) and `pose_left.txt`,
//! one line `tx ty tz qx qy qz qw` per frame: the camera in the world, in TartanAir's NED frame
//! (x north/forward, y east/right, z down). Frames are `0..=scan_num` (default: every pose line).
//! Optional label folders (e.g. `seg_left/`) hold `NNNNNN_left.png`, `NNNNNN_left_seg.png`,
//! `NNNNNN_left.npy` or `NNNNNN_left_seg.npy`. The map frame is the NED world as it is (z points *down*); semantic
//! labels are the raw pixel values; depth in `(0, max_depth]` is kept.
//!
//! **Original** (what MultiLayerMapping's `tartanair_node` reads, reference-behaviour.md §2.6):
//! the same `pose_left.txt` and `image_left/`, depth `depth_left/NNNNNN_left_depth.png` (16-bit,
//! metres × `depth_scaling`), semantics `<semantic_folder>/NNNNNN_left.png` (pixels 8 and 255
//! dropped, class id = value + 1), traversability `<traversability_folder>/NNNNNN_left.png`
//! (pixels 8 dropped). As the original: frame ids run from 2 to `scan_num` inclusive, pixels with
//! depth ≤ 0.1 m are dropped, no depth limit in the reader (`max_range` is the map's, applied when
//! a scan is prepared), and the map frame is the original's z-up world
//! `T_world = G · P · T_ned · P⁻¹` ([`GROUND_ALIGNMENT`], [`NED_TO_CAMERA_AXES`]).
//! One difference: the original builds two clouds per scan, the semantic one without the pixels
//! of semantic value 8/255 and the traversability one without those of traversability 8; a scan
//! here is one point set, so a pixel dropped from the semantics has no depth in the frame at all
//! (no traversability point either), and traversability 8 (or any value but 0 and 1) is `NaN`.
//!
//! **Which layout.** [`TartanAirOptions::layout`] says; the dataset key `tartanair_layout:
//! original | raw | auto` sets it, and `auto` (the default) is [`TartanAirLayout::detect`]: the
//! original layout when `depth_left/` holds a `*_left_depth.png` (the original's conversion
//! script writes them next to TartanAir's `.npy` files, and only the original reads them), else
//! raw. The layout decides the defaults of the label folders (original: `seg_left/`,
//! `traversability_gt/`; raw: none), see `mlmap::dataset::tartanair_camera`.
//!
//! **Camera frame.** Scans keep their points in the optical frame (x right, y down, z forward),
//! `to_map` = the frame's `camera_to_world`, so the scan origin is the camera centre (the
//! original's origin, the translation of its transform).

pub(crate) mod npy;

use std::path::{Path, PathBuf};
use std::str::FromStr;

use mlmap_core::{Scan, Transform};

use crate::error::{parse_exact_numbers, read_text, DatasetError};
use crate::frame::{
    channel_file, check_camera, describe_folder, read_frame, read_rgb, DepthFile, FrameFiles, RgbImage, RgbdFrame,
};
use crate::source::{CameraSource, ScanSource};

/// The pose file of a trajectory folder.
pub const POSES_FILE: &str = "pose_left.txt";
/// The first frame id the original `tartanair_node` reads.
pub const ORIGINAL_FIRST_ID: usize = 2;
/// Semantic pixel values the original drops (its comment calls them sky).
pub const ORIGINAL_DROPPED_CLASSES: [u32; 2] = [8, 255];

/// Optical axes → NED body axes: `x_ned = z_opt`, `y_ned = x_opt`, `z_ned = y_opt`.
pub const OPTICAL_TO_NED: Transform =
    Transform::from_rows([[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]]);
/// The original's `T` (called P in the spec): `(x, y, z) = (y_ned, z_ned, x_ned)`; its inverse
/// is [`OPTICAL_TO_NED`].
pub const NED_TO_CAMERA_AXES: Transform =
    Transform::from_rows([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, 0.0]]);
/// The original's `init_trans_to_ground` (G): `(x, y, z) → (x, z, 1 − y)`, camera-style axes
/// (y down) to z up, lifted by 1 m.
pub const GROUND_ALIGNMENT: Transform =
    Transform::from_rows([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, 1.0]]);

/// The folder layout of a trajectory (see the module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TartanAirLayout {
    /// TartanAir as released: `.npy` depth, the NED world as map frame.
    #[default]
    Raw,
    /// MultiLayerMapping's `tartanair_node` input: 16-bit PNG depth, ids from 2, z-up world.
    Original,
}

impl TartanAirLayout {
    /// `Original` when `dir/depth_left/` holds a `*_left_depth.png`, else `Raw`.
    pub fn detect(dir: &Path) -> Self {
        let entries = std::fs::read_dir(dir.join("depth_left")).into_iter().flatten().flatten();
        let png = entries.into_iter().any(|e| e.file_name().to_str().is_some_and(|n| n.ends_with("_left_depth.png")));
        if png {
            TartanAirLayout::Original
        } else {
            TartanAirLayout::Raw
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            TartanAirLayout::Raw => "raw",
            TartanAirLayout::Original => "original",
        }
    }

    fn first_id(self) -> usize {
        match self {
            TartanAirLayout::Raw => 0,
            TartanAirLayout::Original => ORIGINAL_FIRST_ID,
        }
    }

    /// NED world → map frame.
    fn world_from_ned(self) -> Transform {
        match self {
            TartanAirLayout::Raw => Transform::IDENTITY,
            TartanAirLayout::Original => GROUND_ALIGNMENT.compose(&NED_TO_CAMERA_AXES),
        }
    }
}

impl FromStr for TartanAirLayout {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "raw" => Ok(TartanAirLayout::Raw),
            "original" => Ok(TartanAirLayout::Original),
            other => Err(format!("unknown TartanAir layout `{other}` (original, raw)")),
        }
    }
}

/// How to read a TartanAir folder.
#[derive(Clone, Debug, PartialEq)]
pub struct TartanAirOptions {
    pub layout: TartanAirLayout,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    /// Pixels deeper than this (metres) are left out of scans.
    pub max_depth: f32,
    /// Back-project every `stride`-th row and column (1 = every pixel).
    pub stride: usize,
    /// Original layout: depth PNG units per metre (the original's `depth_scaling`).
    pub depth_scaling: f64,
    /// The last frame id read, inclusive (the original's `scan_num`); `None`: the last pose line.
    pub scan_num: Option<usize>,
    /// Folder (relative to the trajectory) of per-frame semantic label images.
    pub semantic_folder: Option<String>,
    /// Folder (relative to the trajectory) of per-frame traversability images.
    pub traversability_folder: Option<String>,
}

impl Default for TartanAirOptions {
    /// The raw layout with TartanAir's pinhole intrinsics (640×480, fx = fy = 320, cx = 320,
    /// cy = 240), 40 m, every pixel, no label folders.
    fn default() -> Self {
        TartanAirOptions {
            layout: TartanAirLayout::Raw,
            fx: 320.0,
            fy: 320.0,
            cx: 320.0,
            cy: 240.0,
            max_depth: 40.0,
            stride: 1,
            depth_scaling: 1000.0,
            scan_num: None,
            semantic_folder: None,
            traversability_folder: None,
        }
    }
}

impl TartanAirOptions {
    /// The original layout with the original loader's defaults (`depth_scaling` 1000,
    /// `seg_left/`, `traversability_gt/`, no depth limit); the intrinsics stay TartanAir's
    /// (the original's code defaults are KITTI's, and every original config sets 320/320/320/240).
    pub fn original() -> Self {
        TartanAirOptions {
            layout: TartanAirLayout::Original,
            max_depth: f32::INFINITY,
            semantic_folder: Some("seg_left".into()),
            traversability_folder: Some("traversability_gt".into()),
            ..Default::default()
        }
    }
}

/// An opened trajectory: poses are read up front, images on demand.
#[derive(Clone, Debug)]
pub struct TartanAir {
    dir: PathBuf,
    options: TartanAirOptions,
    /// Optical frame → map frame of every frame read, from the layout's first id on.
    camera_to_world: Vec<Transform>,
}

impl TartanAir {
    /// Opens a trajectory folder; the frames are the layout's first id (0 or 2) to `scan_num`
    /// (default: the last line of `pose_left.txt`).
    pub fn open(dir: impl AsRef<Path>, options: TartanAirOptions) -> Result<Self, DatasetError> {
        let dir = dir.as_ref().to_path_buf();
        check_camera(&dir, "TartanAir", [options.fx, options.fy, options.cx, options.cy], options.stride)?;
        if !(options.depth_scaling.is_finite() && options.depth_scaling > 0.0) {
            return Err(DatasetError::invalid(&dir, format!("bad TartanAir depth_scaling {}", options.depth_scaling)));
        }
        let path = dir.join(POSES_FILE);
        let poses = read_tartan_poses(&path)?;
        let last = match options.scan_num {
            Some(n) if n >= poses.len() => {
                return Err(DatasetError::invalid(
                    &path,
                    format!("scan_num {n} needs {} pose lines (frames 0..={n}), the file has {}", n + 1, poses.len()),
                ))
            }
            Some(n) => n,
            None => {
                let frames = last_depth_id(&dir, options.layout);
                if let Some(id) = frames.filter(|&id| id >= poses.len()) {
                    return Err(DatasetError::invalid(
                        &path,
                        format!(
                            "{} pose lines, but depth_left/ holds frames up to {id}: the poses are incomplete \
                             (set scan_num to map the frames that have poses)",
                            poses.len()
                        ),
                    ));
                }
                poses.len() - 1
            }
        };
        let world = options.layout.world_from_ned();
        let camera_to_world = poses
            .iter()
            .take(last + 1)
            .skip(options.layout.first_id())
            .map(|pose| world.compose(pose).compose(&OPTICAL_TO_NED))
            .collect();
        Ok(TartanAir { dir, options, camera_to_world })
    }

    /// Number of frames read (for the original layout, `scan_num − 1`: ids 2..=scan_num).
    pub fn len(&self) -> usize {
        self.camera_to_world.len()
    }

    pub fn is_empty(&self) -> bool {
        self.camera_to_world.is_empty()
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn options(&self) -> &TartanAirOptions {
        &self.options
    }

    pub fn layout(&self) -> TartanAirLayout {
        self.options.layout
    }

    /// The file id (`NNNNNN`, the line of `pose_left.txt`) of frame `i`.
    pub fn frame_id(&self, i: usize) -> usize {
        self.options.layout.first_id() + i
    }

    /// Optical frame → map frame of frame `i`.
    pub fn camera_to_world(&self, i: usize) -> Option<Transform> {
        self.camera_to_world.get(i).copied()
    }

    pub fn image_path(&self, i: usize) -> PathBuf {
        self.dir.join("image_left").join(format!("{:06}_left.png", self.frame_id(i)))
    }

    pub fn depth_path(&self, i: usize) -> PathBuf {
        let extension = match self.options.layout {
            TartanAirLayout::Raw => "npy",
            TartanAirLayout::Original => "png",
        };
        self.dir.join("depth_left").join(format!("{:06}_left_depth.{extension}", self.frame_id(i)))
    }

    /// Frame `i`: RGB, depth, pose and the configured label channels.
    pub fn frame(&self, i: usize) -> Result<RgbdFrame, DatasetError> {
        self.read(i, true)
    }

    /// Scan `i`: the valid pixels (depth in `(0, max_depth]`, every `stride`-th row and column)
    /// back-projected into the optical frame, with `to_map = camera_to_world`.
    pub fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        Ok(self.read(i, false)?.scan(self.options.max_depth, self.options.stride))
    }

    /// The RGB image of frame `i`.
    pub fn rgb(&self, i: usize) -> Result<RgbImage, DatasetError> {
        self.check_index(i)?;
        read_rgb(&self.image_path(i))
    }

    fn read(&self, i: usize, with_image: bool) -> Result<RgbdFrame, DatasetError> {
        let camera_to_world = self.check_index(i)?;
        let o = &self.options;
        let id = self.frame_id(i);
        let (depth, names) = match o.layout {
            TartanAirLayout::Raw => (
                DepthFile::Npy(self.depth_path(i)),
                ["_left.png", "_left_seg.png", "_left.npy", "_left_seg.npy"].map(|s| format!("{id:06}{s}")).to_vec(),
            ),
            TartanAirLayout::Original => (
                DepthFile::Png16 { path: self.depth_path(i), scaling: o.depth_scaling },
                vec![format!("{id:06}_left.png")],
            ),
        };
        let files = FrameFiles {
            image: self.image_path(i),
            depth,
            labels: channel_file(&self.dir, &o.semantic_folder, id, &names)?,
            traversability: channel_file(&self.dir, &o.traversability_folder, id, &names)?,
        };
        let mut frame = read_frame(files, [o.fx, o.fy, o.cx, o.cy], camera_to_world, with_image)?;
        if o.layout == TartanAirLayout::Original {
            apply_original_semantics(&mut frame);
        }
        Ok(frame)
    }

    fn check_index(&self, i: usize) -> Result<Transform, DatasetError> {
        self.camera_to_world(i).ok_or_else(|| DatasetError::ScanIndex {
            path: self.dir.clone(),
            index: i,
            len: self.len(),
        })
    }

    /// One line for logs.
    pub fn describe(&self) -> String {
        let folder = |f: &Option<String>| describe_folder(&self.dir, f);
        let o = &self.options;
        let layout = match o.layout {
            TartanAirLayout::Raw => "NED world as map frame".to_string(),
            TartanAirLayout::Original => format!(
                "original layout (ids {}.., z-up world G·P·T_ned·P⁻¹, depth PNG / {})",
                ORIGINAL_FIRST_ID, o.depth_scaling
            ),
        };
        format!(
            "TartanAir {}: {} frames, {layout}, fx {} fy {} cx {} cy {}, max depth {} m, stride {}, \
             semantics {}, traversability {}",
            self.dir.display(),
            self.len(),
            o.fx,
            o.fy,
            o.cx,
            o.cy,
            o.max_depth,
            o.stride,
            folder(&o.semantic_folder),
            folder(&o.traversability_folder),
        )
    }
}

/// The original's semantic rule: values 8 and 255 are dropped (class 0 here, and no depth, so
/// no point), the others are class `value + 1`.
fn apply_original_semantics(frame: &mut RgbdFrame) {
    let Some(labels) = &mut frame.labels else { return };
    for (label, depth) in labels.iter_mut().zip(&mut frame.depth) {
        if ORIGINAL_DROPPED_CLASSES.contains(label) {
            *label = 0;
            *depth = 0.0;
        } else {
            *label += 1;
        }
    }
}

impl ScanSource for TartanAir {
    fn len(&self) -> usize {
        TartanAir::len(self)
    }

    fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        TartanAir::scan(self, i)
    }

    fn rgb(&self, i: usize) -> Result<Option<RgbImage>, DatasetError> {
        TartanAir::rgb(self, i).map(Some)
    }

    fn describe(&self) -> String {
        TartanAir::describe(self)
    }
}

impl CameraSource for TartanAir {
    fn frame(&self, i: usize) -> Result<RgbdFrame, DatasetError> {
        TartanAir::frame(self, i)
    }

    fn max_depth(&self) -> f32 {
        self.options.max_depth
    }

    fn stride(&self) -> usize {
        self.options.stride
    }
}

/// The highest frame id of the layout's depth files in `depth_left/` (`None`: none, or no folder).
fn last_depth_id(dir: &Path, layout: TartanAirLayout) -> Option<usize> {
    let suffix = match layout {
        TartanAirLayout::Raw => "_left_depth.npy",
        TartanAirLayout::Original => "_left_depth.png",
    };
    std::fs::read_dir(dir.join("depth_left"))
        .ok()?
        .flatten()
        .filter_map(|e| e.file_name().to_str()?.strip_suffix(suffix)?.parse::<usize>().ok())
        .max()
}

/// Reads `pose_left.txt`: one `tx ty tz qx qy qz qw` line per frame (trailing blank lines allowed).
fn read_tartan_poses(path: &Path) -> Result<Vec<Transform>, DatasetError> {
    let text = read_text(path)?;
    let lines: Vec<&str> = text.trim_end().lines().collect();
    if lines.is_empty() {
        return Err(DatasetError::EmptyFile { path: path.to_path_buf() });
    }
    let mut poses = Vec::with_capacity(lines.len());
    for (n, line) in lines.iter().enumerate() {
        let [tx, ty, tz, qx, qy, qz, qw] = parse_exact_numbers::<7>(path, n + 1, line)?;
        let values = [tx, ty, tz, qx, qy, qz, qw];
        if !values.iter().all(|v| v.is_finite()) {
            return Err(DatasetError::syntax(path, n + 1, "pose has a non-finite value"));
        }
        if (qx * qx + qy * qy + qz * qz + qw * qw).sqrt() < 1e-6 {
            return Err(DatasetError::syntax(path, n + 1, "pose quaternion has zero length"));
        }
        poses.push(Transform::from_translation_quaternion([tx, ty, tz], [qx, qy, qz, qw]));
    }
    Ok(poses)
}

#[cfg(test)]
mod original_tests;
#[cfg(test)]
mod tests;
