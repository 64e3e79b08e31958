//! Plain RGB-D folders (`format: rgbd`): the layout `mlmap demo` writes into
//! `DIR/frames/`, and any camera recording converted to it.
//!
//! ```text
//! DIR/rgb/NNNNNN.png             RGB (8-bit), frame NNNNNN (6 digits, from 000000)
//! DIR/depth/NNNNNN.npy           float32 (H, W): depth along the optical axis in metres, 0 = none
//! DIR/poses.txt                  one line per frame: 12 numbers, the row-major 3×4 [R | t]
//!                                of the optical frame (x right, y down, z forward) in the map frame
//! DIR/semantic/NNNNNN.png        optional: class ids (8- or 16-bit grey); 255 = no label
//! DIR/traversability/NNNNNN.png  optional: 1 traversable, 0 not, anything else (255) unknown
//! ```
//!
//! The pinhole intrinsics (`fx`, `fy`, `cx`, `cy`) are not in the folder: they
//! come with the options (in a dataset YAML such as the `dataset.yaml` the demo
//! writes next to the frames). The number of frames is the number of lines of
//! `poses.txt`; every frame must have its RGB and depth files, and a label
//! folder, when configured and present, a file for every frame.
//!
//! Scans keep their points in the optical frame with `to_map` = the pose, so
//! the scan origin is the camera centre. Labels are the raw pixel values
//! except 255 (the training set's "no surface"), which becomes 0 (unlabelled);
//! traversability pixels 0 and 1 are kept as 0.0 / 1.0, other values become `NaN`.
//! The same labels are the source's ground truth ([`ScanSource::ground_truth`]).

use std::path::{Path, PathBuf};

use mlmap_core::{Scan, Transform};

use crate::error::{parse_exact_numbers, read_text, DatasetError};
use crate::frame::{
    channel_file, check_camera, describe_folder, read_frame, read_rgb, DepthFile, FrameFiles, RgbImage, RgbdFrame,
};
use crate::source::{CameraSource, ScanSource};
use crate::tartanair::npy::npy_bytes;

/// The pose file of an RGB-D folder.
pub const POSES_FILE: &str = "poses.txt";
/// Label value that means "no label" in the semantic PNGs.
pub const NO_LABEL: u32 = 255;

/// How to read an RGB-D folder.
#[derive(Clone, Debug, PartialEq)]
pub struct RgbdOptions {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    /// Pixels deeper than this (metres) are left out of scans.
    pub max_depth: f32,
    /// Back-project every `stride`-th row and column (1 = every pixel).
    pub stride: usize,
    /// Folder (relative to the dataset) of per-frame semantic label images.
    pub semantic_folder: Option<String>,
    /// Folder (relative to the dataset) of per-frame traversability images.
    pub traversability_folder: Option<String>,
}

/// An opened RGB-D folder: poses are read up front, images on demand.
#[derive(Clone, Debug)]
pub struct Rgbd {
    dir: PathBuf,
    options: RgbdOptions,
    poses: Vec<Transform>,
}

impl Rgbd {
    /// Opens `dir`; checks the intrinsics, the pose file and the `rgb/` and `depth/` folders.
    pub fn open(dir: impl AsRef<Path>, options: RgbdOptions) -> Result<Self, DatasetError> {
        let dir = dir.as_ref().to_path_buf();
        check_camera(&dir, "RGB-D", [options.fx, options.fy, options.cx, options.cy], options.stride)?;
        for sub in ["rgb", "depth"] {
            if !dir.join(sub).is_dir() {
                return Err(DatasetError::invalid(&dir.join(sub), "RGB-D folder is missing"));
            }
        }
        let poses = read_poses(&dir.join(POSES_FILE))?;
        Ok(Rgbd { dir, options, poses })
    }

    pub fn len(&self) -> usize {
        self.poses.len()
    }

    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn options(&self) -> &RgbdOptions {
        &self.options
    }

    /// Optical frame → map frame of frame `i`.
    pub fn pose(&self, i: usize) -> Option<Transform> {
        self.poses.get(i).copied()
    }

    pub fn image_path(&self, i: usize) -> PathBuf {
        self.dir.join("rgb").join(format!("{i:06}.png"))
    }

    pub fn depth_path(&self, i: usize) -> PathBuf {
        self.dir.join("depth").join(format!("{i:06}.npy"))
    }

    /// Frame `i`: RGB, depth, pose and the configured label channels.
    pub fn frame(&self, i: usize) -> Result<RgbdFrame, DatasetError> {
        let camera_to_world = self.check_index(i)?;
        let o = &self.options;
        let names = ["png", "npy"].map(|e| format!("{i:06}.{e}"));
        let files = FrameFiles {
            image: self.image_path(i),
            depth: DepthFile::Npy(self.depth_path(i)),
            labels: channel_file(&self.dir, &o.semantic_folder, i, &names)?,
            traversability: channel_file(&self.dir, &o.traversability_folder, i, &names)?,
        };
        let mut frame = read_frame(files, [o.fx, o.fy, o.cx, o.cy], camera_to_world, true)?;
        frame.labels = frame.labels.map(|l| l.into_iter().map(unlabel).collect());
        Ok(frame)
    }

    /// Scan `i`: the pixels with depth in `(0, max_depth]` (every `stride`-th row and
    /// column) in the optical frame, with the configured label channels.
    pub fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        Ok(self.frame(i)?.scan(self.options.max_depth, self.options.stride))
    }

    fn check_index(&self, i: usize) -> Result<Transform, DatasetError> {
        self.pose(i).ok_or_else(|| DatasetError::ScanIndex { path: self.dir.clone(), index: i, len: self.len() })
    }

    /// One line for logs.
    pub fn describe(&self) -> String {
        let folder = |f: &Option<String>| describe_folder(&self.dir, f);
        let o = &self.options;
        format!(
            "RGB-D {}: {} frames, fx {} fy {} cx {} cy {}, max depth {} m, stride {}, semantics {}, traversability {}",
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

/// 255 ("no label") → 0 (unlabelled).
fn unlabel(l: u32) -> u32 {
    if l == NO_LABEL {
        0
    } else {
        l
    }
}

impl ScanSource for Rgbd {
    fn len(&self) -> usize {
        Rgbd::len(self)
    }

    fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        Rgbd::scan(self, i)
    }

    fn ground_truth(&self, i: usize) -> Result<Option<Vec<u32>>, DatasetError> {
        if self.options.semantic_folder.is_none() {
            return Ok(None);
        }
        Ok(Rgbd::scan(self, i)?.labels)
    }

    fn rgb(&self, i: usize) -> Result<Option<RgbImage>, DatasetError> {
        self.check_index(i)?;
        read_rgb(&self.image_path(i)).map(Some)
    }

    fn describe(&self) -> String {
        Rgbd::describe(self)
    }
}

impl CameraSource for Rgbd {
    fn frame(&self, i: usize) -> Result<RgbdFrame, DatasetError> {
        Rgbd::frame(self, i)
    }

    fn max_depth(&self) -> f32 {
        self.options.max_depth
    }

    fn stride(&self) -> usize {
        self.options.stride
    }
}

/// Reads `poses.txt`: 12 numbers (row-major 3×4) per line, trailing blank lines allowed.
pub fn read_poses(path: &Path) -> Result<Vec<Transform>, DatasetError> {
    let text = read_text(path)?;
    let mut poses = Vec::new();
    for (n, line) in text.trim_end().lines().enumerate() {
        let v = parse_exact_numbers::<12>(path, n + 1, line)?;
        if !v.iter().all(|x| x.is_finite()) {
            return Err(DatasetError::syntax(path, n + 1, "pose has a non-finite value"));
        }
        poses.push(Transform::from_row_major(&v));
    }
    if poses.is_empty() {
        return Err(DatasetError::EmptyFile { path: path.to_path_buf() });
    }
    Ok(poses)
}

/// Writes `poses.txt` (values printed so that they read back exactly).
pub fn write_poses(path: &Path, poses: &[Transform]) -> Result<(), DatasetError> {
    let mut text = String::new();
    for p in poses {
        let values: Vec<String> = p.to_row_major().iter().map(|v| format!("{v:?}")).collect();
        text.push_str(&values.join(" "));
        text.push('\n');
    }
    mlmap_core::atomic::write_bytes_atomic(path, text.as_bytes()).map_err(|e| DatasetError::io(path, e))
}

/// Writes a depth image as a float32 `(height, width)` `.npy` file.
pub fn write_depth(path: &Path, width: usize, height: usize, depth: &[f32]) -> Result<(), DatasetError> {
    if depth.len() != width * height {
        return Err(DatasetError::Unwritable {
            path: path.to_path_buf(),
            reason: format!("{} depth values for a {width}×{height} image", depth.len()),
        });
    }
    let data: Vec<u8> = depth.iter().flat_map(|d| d.to_le_bytes()).collect();
    mlmap_core::atomic::write_bytes_atomic(path, &npy_bytes("<f4", (height, width), &data))
        .map_err(|e| DatasetError::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use mlmap_core::TRAVERSABILITY;

    fn options() -> RgbdOptions {
        RgbdOptions {
            fx: 2.0,
            fy: 2.0,
            cx: 1.5,
            cy: 1.0,
            max_depth: 10.0,
            stride: 1,
            semantic_folder: Some("semantic".into()),
            traversability_folder: Some("traversability".into()),
        }
    }

    /// A 4×3 two-frame folder; frame 1's pose is a 1 m shift along x.
    fn folder(dir: &Path) {
        for sub in ["rgb", "depth", "semantic", "traversability"] {
            std::fs::create_dir_all(dir.join(sub)).unwrap();
        }
        let poses = [Transform::IDENTITY, Transform::from_translation([1.0, 0.0, 0.0])];
        write_poses(&dir.join(POSES_FILE), &poses).unwrap();
        for i in 0..2 {
            let name = format!("{i:06}");
            image::RgbImage::from_pixel(4, 3, image::Rgb([10, 20, 30]))
                .save(dir.join("rgb").join(format!("{name}.png")))
                .unwrap();
            let mut depth = vec![2.0f32; 12];
            depth[0] = 0.0;
            depth[1] = 11.0;
            write_depth(&dir.join("depth").join(format!("{name}.npy")), 4, 3, &depth).unwrap();
            let labels: Vec<u8> = (0..12).map(|k| if k == 2 { 255 } else { 3 }).collect();
            image::GrayImage::from_raw(4, 3, labels)
                .unwrap()
                .save(dir.join("semantic").join(format!("{name}.png")))
                .unwrap();
            let trav: Vec<u8> = (0..12).map(|k| [0, 1, 255][k % 3]).collect();
            image::GrayImage::from_raw(4, 3, trav)
                .unwrap()
                .save(dir.join("traversability").join(format!("{name}.png")))
                .unwrap();
        }
    }

    #[test]
    fn reads_what_the_writers_wrote() {
        let d = tempfile::tempdir().unwrap();
        folder(d.path());
        let rgbd = Rgbd::open(d.path(), options()).unwrap();
        assert_eq!(rgbd.len(), 2);
        assert_eq!(rgbd.pose(1), Some(Transform::from_translation([1.0, 0.0, 0.0])));
        let scan = rgbd.scan(1).unwrap();
        // Pixel 0 has no depth, pixel 1 is beyond max_depth.
        assert_eq!(scan.len(), 10);
        assert_eq!(scan.points[0], [(2.0 - 1.5) * 2.0 / 2.0, -1.0, 2.0]);
        let labels = scan.labels.as_ref().unwrap();
        assert_eq!((labels[0], labels[1]), (0, 3), "255 reads as 0");
        let trav = scan.field(TRAVERSABILITY).unwrap();
        assert!(trav[0].is_nan() && trav[1] == 0.0 && trav[2] == 1.0);
        assert_eq!(scan.to_map, Transform::from_translation([1.0, 0.0, 0.0]));
        assert_eq!(ScanSource::ground_truth(&rgbd, 1).unwrap().as_ref(), scan.labels.as_ref());
        let frame = rgbd.frame(0).unwrap();
        assert_eq!(frame.valid_pixels(10.0, 1).len(), 10);
        assert_eq!(frame.valid_pixels(10.0, 2), vec![2, 8, 10]);
    }

    #[test]
    fn missing_files_are_errors_naming_them() {
        let d = tempfile::tempdir().unwrap();
        folder(d.path());
        std::fs::remove_file(d.path().join("depth").join("000001.npy")).unwrap();
        std::fs::remove_file(d.path().join("semantic").join("000000.png")).unwrap();
        let rgbd = Rgbd::open(d.path(), options()).unwrap();
        let e = rgbd.scan(1).unwrap_err().to_string();
        assert!(e.contains("000001.npy"), "{e}");
        let e = rgbd.scan(0).unwrap_err().to_string();
        assert!(e.contains("000000.png") && e.contains("no label file"), "{e}");
        assert!(rgbd.scan(2).unwrap_err().to_string().contains("no scan 2"));
        std::fs::remove_file(d.path().join(POSES_FILE)).unwrap();
        assert!(Rgbd::open(d.path(), options()).unwrap_err().to_string().contains(POSES_FILE));
        let bad = RgbdOptions { fx: 0.0, ..options() };
        assert!(Rgbd::open(d.path(), bad).unwrap_err().to_string().contains("intrinsics"));
    }
}
