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
use crate::frame::{channel_file, check_camera, describe_folder, read_frame, FrameFiles, RgbdFrame};
use crate::source::{CameraSource, ScanSource};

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
        check_camera(&dir, "TartanAir", [options.fx, options.fy, options.cx, options.cy], options.stride)?;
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
    pub fn frame(&self, i: usize) -> Result<RgbdFrame, DatasetError> {
        self.read(i, true)
    }

    /// Scan `i`: the valid pixels (depth in `(0, max_depth]`, every `stride`-th row and column)
    /// back-projected into the optical frame, with `to_map = camera_to_world`.
    pub fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        Ok(self.read(i, false)?.scan(self.options.max_depth, self.options.stride))
    }

    fn read(&self, i: usize, with_image: bool) -> Result<RgbdFrame, DatasetError> {
        let camera_to_world = self.check_index(i)?;
        let o = &self.options;
        let names = ["_left.png", "_left_seg.png", "_left.npy", "_left_seg.npy"].map(|s| format!("{i:06}{s}"));
        let files = FrameFiles {
            image: self.image_path(i),
            depth: self.depth_path(i),
            labels: channel_file(&self.dir, &o.semantic_folder, i, &names)?,
            traversability: channel_file(&self.dir, &o.traversability_folder, i, &names)?,
        };
        read_frame(files, [o.fx, o.fy, o.cx, o.cy], camera_to_world, with_image)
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
        TartanAir::frame(self, i)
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

#[cfg(test)]
mod tests;
