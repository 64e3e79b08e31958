//! TartanAir trajectory folders (one camera, the left one).
//!
//! A folder holds `image_left/NNNNNN_left.png` (RGB), `depth_left/NNNNNN_left_depth.npy`
//! (float32 `(H, W)`, metres, z-depth) and `pose_left.txt`, one line `tx ty tz qx qy qz qw` per
//! frame: the camera in the world, in TartanAir's NED frame (x north/forward, y east/right,
//! z down). Optional per-frame label folders (e.g. `seg_left/`) hold `NNNNNN_left.png`,
//! `NNNNNN_left_seg.png`, `NNNNNN_left.npy` or `NNNNNN_left_seg.npy`.
//!
//! **Map frame.** The map frame is the NED world of `pose_left.txt`, used as it is: no ground
//! alignment, no +1 m offset (the original C++ loader rotated NED to a z-up frame and lifted it
//! by 1 m; we do not). Note that z points *down* in this frame.
//!
//! **Camera frame.** Scans keep their points in the optical frame (x right, y down, z forward);
//! `to_map = pose · P`, where `P` maps optical to NED body axes,
//! `(x_ned, y_ned, z_ned) = (z_opt, x_opt, y_opt)`. So the scan origin is the camera centre.
//!
//! **Channels.** Semantic labels are the raw pixel values (no +1 and no dropped ids, unlike the
//! original: map them with a label set if needed). Traversability pixels 0 and 1 are kept as
//! 0.0 / 1.0; any other integer value (e.g. 8 or 255, "unknown") becomes `NaN`; float `.npy`
//! traversability in `[0, 1]` is kept, other values become `NaN`.

pub(crate) mod npy;

use std::path::{Path, PathBuf};

use mlmap_core::{Scan, Transform};

use crate::error::{parse_exact_numbers, read_text, DatasetError};
use crate::rgbd::valid_depth_pixels;
use crate::source::{optical_point, CameraSource, RgbdFrame, ScanSource};
use npy::{read_npy_f32, read_npy_u32};

/// Per-pixel labels and traversability of one frame, where configured.
type Channels = (Option<Vec<u32>>, Option<Vec<f32>>);

/// How to read a TartanAir folder.
#[derive(Clone, Debug, PartialEq)]
pub struct TartanAirOptions {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    /// Pixels deeper than this (metres) are left out of scans.
    pub max_depth: f32,
    /// Back-project every `stride`-th row and column (1 = every pixel).
    pub stride: usize,
    /// Folder (relative to the trajectory) of per-frame semantic label images.
    pub semantic_folder: Option<String>,
    /// Folder (relative to the trajectory) of per-frame traversability images.
    pub traversability_folder: Option<String>,
}

impl Default for TartanAirOptions {
    /// TartanAir's pinhole intrinsics (640×480, fx = fy = 320, cx = 320, cy = 240), 40 m, every pixel.
    fn default() -> Self {
        TartanAirOptions {
            fx: 320.0,
            fy: 320.0,
            cx: 320.0,
            cy: 240.0,
            max_depth: 40.0,
            stride: 1,
            semantic_folder: None,
            traversability_folder: None,
        }
    }
}

/// One decoded frame.
#[derive(Clone, Debug)]
pub struct TartanFrame {
    pub width: usize,
    pub height: usize,
    /// Row-major RGB, 3 bytes per pixel.
    pub rgb: Vec<u8>,
    /// Row-major z-depth in metres; 0 where invalid (non-finite or ≤ 0).
    pub depth: Vec<f32>,
    /// Optical camera frame (x right, y down, z forward) → world (NED): `pose · P`.
    pub camera_to_world: Transform,
    /// Raw label per pixel, when a semantic folder is configured and exists.
    pub labels: Option<Vec<u32>>,
    /// Traversability per pixel (0, 1, or `NaN` for unknown), when configured and present.
    pub traversability: Option<Vec<f32>>,
}

/// An opened trajectory: poses are read up front, images on demand.
#[derive(Clone, Debug)]
pub struct TartanAir {
    dir: PathBuf,
    options: TartanAirOptions,
    /// `pose · P` for every frame.
    camera_to_world: Vec<Transform>,
}

/// Optical axes → NED body axes: `x_ned = z_opt`, `y_ned = x_opt`, `z_ned = y_opt`.
pub const OPTICAL_TO_NED: Transform =
    Transform::from_rows([[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]]);

impl TartanAir {
    /// Opens a trajectory folder; the number of frames is the number of lines of `pose_left.txt`.
    pub fn open(dir: impl AsRef<Path>, options: TartanAirOptions) -> Result<Self, DatasetError> {
        let dir = dir.as_ref().to_path_buf();
        if options.stride == 0 {
            return Err(DatasetError::invalid(&dir, "TartanAir stride must be at least 1"));
        }
        let intrinsics = [options.fx, options.fy, options.cx, options.cy];
        if !intrinsics.iter().all(|v| v.is_finite()) || options.fx <= 0.0 || options.fy <= 0.0 {
            return Err(DatasetError::invalid(&dir, format!("bad TartanAir intrinsics {intrinsics:?}")));
        }
        let camera_to_world =
            read_tartan_poses(&dir.join("pose_left.txt"))?.iter().map(|pose| pose.compose(&OPTICAL_TO_NED)).collect();
        Ok(TartanAir { dir, options, camera_to_world })
    }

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

    /// Optical frame → world of frame `i`.
    pub fn camera_to_world(&self, i: usize) -> Option<Transform> {
        self.camera_to_world.get(i).copied()
    }

    pub fn image_path(&self, i: usize) -> PathBuf {
        self.dir.join("image_left").join(format!("{i:06}_left.png"))
    }

    pub fn depth_path(&self, i: usize) -> PathBuf {
        self.dir.join("depth_left").join(format!("{i:06}_left_depth.npy"))
    }

    /// Frame `i`: RGB, depth, pose and the configured label channels.
    pub fn frame(&self, i: usize) -> Result<TartanFrame, DatasetError> {
        let camera_to_world = self.check_index(i)?;
        let (width, height, depth) = self.depth(i)?;
        let image_path = self.image_path(i);
        let image = decode_png(&image_path)?.to_rgb8();
        check_size(&image_path, (image.width() as usize, image.height() as usize), (width, height))?;
        let (labels, traversability) = self.channels(i, width, height)?;
        Ok(TartanFrame { width, height, rgb: image.into_raw(), depth, camera_to_world, labels, traversability })
    }

    /// Scan `i`: the valid pixels (depth in `(0, max_depth]`, every `stride`-th row and column)
    /// back-projected into the optical frame, with `to_map = camera_to_world`.
    pub fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        let camera_to_world = self.check_index(i)?;
        let (width, height, depth) = self.depth(i)?;
        let (labels, traversability) = self.channels(i, width, height)?;
        let o = &self.options;
        let pixels = valid_depth_pixels(&depth, width, height, o.max_depth, o.stride);
        let points: Vec<[f32; 3]> =
            pixels.iter().map(|&p| optical_point(p % width, p / width, depth[p], o.fx, o.fy, o.cx, o.cy)).collect();
        let mut scan = Scan::in_sensor_frame(points, camera_to_world);
        scan.labels = labels.map(|l| pixels.iter().map(|&p| l[p]).collect());
        scan.traversability = traversability.map(|t| pixels.iter().map(|&p| t[p]).collect());
        Ok(scan)
    }

    /// Width, height and depth (0 where invalid) of frame `i`.
    fn depth(&self, i: usize) -> Result<(usize, usize, Vec<f32>), DatasetError> {
        let array = read_npy_f32(&self.depth_path(i))?;
        let depth = array.data.into_iter().map(|d| if d.is_finite() && d > 0.0 { d } else { 0.0 }).collect();
        Ok((array.width, array.height, depth))
    }

    /// The label channels of frame `i` whose folders are configured and exist.
    fn channels(&self, i: usize, width: usize, height: usize) -> Result<Channels, DatasetError> {
        let labels = match self.channel_file(&self.options.semantic_folder, i)? {
            Some(path) => Some(read_labels(&path, width, height)?),
            None => None,
        };
        let traversability = match self.channel_file(&self.options.traversability_folder, i)? {
            Some(path) => Some(read_traversability(&path, width, height)?),
            None => None,
        };
        Ok((labels, traversability))
    }

    /// The file of frame `i` in a channel folder; `None` when no folder is configured or the
    /// folder does not exist, an error when the folder exists without a file for the frame.
    fn channel_file(&self, folder: &Option<String>, i: usize) -> Result<Option<PathBuf>, DatasetError> {
        let Some(folder) = folder else { return Ok(None) };
        let folder = self.dir.join(folder);
        if !folder.is_dir() {
            return Ok(None);
        }
        let names = ["_left.png", "_left_seg.png", "_left.npy", "_left_seg.npy"].map(|s| format!("{i:06}{s}"));
        match names.iter().map(|n| folder.join(n)).find(|p| p.is_file()) {
            Some(path) => Ok(Some(path)),
            None => Err(DatasetError::invalid(
                &folder.join(&names[0]),
                format!("no label file for frame {i} (tried {})", names.join(", ")),
            )),
        }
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
        let folder = |f: &Option<String>| match f {
            None => "none".to_string(),
            Some(f) if self.dir.join(f).is_dir() => format!("{f}/"),
            Some(f) => format!("{f}/ (absent)"),
        };
        let o = &self.options;
        format!(
            "TartanAir {}: {} frames, NED world as map frame, fx {} fy {} cx {} cy {}, max depth {} m, stride {}, \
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

impl ScanSource for TartanAir {
    fn len(&self) -> usize {
        TartanAir::len(self)
    }

    fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        TartanAir::scan(self, i)
    }

    fn describe(&self) -> String {
        TartanAir::describe(self)
    }
}

impl CameraSource for TartanAir {
    fn frame(&self, i: usize) -> Result<RgbdFrame, DatasetError> {
        let f = TartanAir::frame(self, i)?;
        let o = &self.options;
        Ok(RgbdFrame {
            width: f.width,
            height: f.height,
            rgb: f.rgb,
            depth: f.depth,
            fx: o.fx,
            fy: o.fy,
            cx: o.cx,
            cy: o.cy,
            camera_to_world: f.camera_to_world,
            labels: f.labels,
            traversability: f.traversability,
            image_path: self.image_path(i),
        })
    }

    fn max_depth(&self) -> f32 {
        self.options.max_depth
    }

    fn stride(&self) -> usize {
        self.options.stride
    }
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

pub(crate) fn decode_png(path: &Path) -> Result<image::DynamicImage, DatasetError> {
    let bytes = crate::error::read_bytes(path)?;
    image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
        .map_err(|e| DatasetError::invalid(path, format!("cannot decode PNG: {e}")))
}

pub(crate) fn check_size(path: &Path, found: (usize, usize), expected: (usize, usize)) -> Result<(), DatasetError> {
    if found == expected {
        return Ok(());
    }
    Err(DatasetError::invalid(
        path,
        format!("image is {}x{}, the depth image is {}x{}", found.0, found.1, expected.0, expected.1),
    ))
}

/// Integer pixel values of a grayscale PNG (8 or 16 bit) or an integer `.npy`.
fn read_integer_image(path: &Path, width: usize, height: usize) -> Result<Vec<u32>, DatasetError> {
    if path.extension().is_some_and(|e| e == "npy") {
        let array = read_npy_u32(path)?;
        check_size(path, (array.width, array.height), (width, height))?;
        return Ok(array.data);
    }
    let image = decode_png(path)?;
    check_size(path, (image.width() as usize, image.height() as usize), (width, height))?;
    match image {
        image::DynamicImage::ImageLuma8(img) => Ok(img.into_raw().into_iter().map(u32::from).collect()),
        image::DynamicImage::ImageLuma16(img) => Ok(img.into_raw().into_iter().map(u32::from).collect()),
        other => Err(DatasetError::invalid(
            path,
            format!("label image must be 8- or 16-bit grayscale, not {:?}", other.color()),
        )),
    }
}

pub(crate) fn read_labels(path: &Path, width: usize, height: usize) -> Result<Vec<u32>, DatasetError> {
    read_integer_image(path, width, height)
}

pub(crate) fn read_traversability(path: &Path, width: usize, height: usize) -> Result<Vec<f32>, DatasetError> {
    if path.extension().is_some_and(|e| e == "npy") {
        if let Ok(array) = read_npy_f32(path) {
            check_size(path, (array.width, array.height), (width, height))?;
            return Ok(array.data.into_iter().map(|t| if (0.0..=1.0).contains(&t) { t } else { f32::NAN }).collect());
        }
    }
    let values = read_integer_image(path, width, height)?;
    Ok(values.into_iter().map(|t| if t <= 1 { t as f32 } else { f32::NAN }).collect())
}

#[cfg(test)]
mod tests;
