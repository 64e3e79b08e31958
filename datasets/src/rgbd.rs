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
use crate::source::{optical_point, CameraSource, RgbdFrame, ScanSource};
use crate::tartanair::npy::{npy_bytes, read_npy_f32};
use crate::tartanair::{check_size, decode_png, read_labels, read_traversability};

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
        if options.stride == 0 {
            return Err(DatasetError::invalid(&dir, "RGB-D stride must be at least 1"));
        }
        let intrinsics = [options.fx, options.fy, options.cx, options.cy];
        if !intrinsics.iter().all(|v| v.is_finite()) || options.fx <= 0.0 || options.fy <= 0.0 {
            return Err(DatasetError::invalid(&dir, format!("bad RGB-D intrinsics {intrinsics:?}")));
        }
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
        let (width, height, depth) = self.depth(i)?;
        let image_path = self.image_path(i);
        let image = decode_png(&image_path)?.to_rgb8();
        check_size(&image_path, (image.width() as usize, image.height() as usize), (width, height))?;
        let labels = match self.channel_file(&self.options.semantic_folder, i)? {
            Some(path) => Some(read_labels(&path, width, height)?.into_iter().map(unlabel).collect()),
            None => None,
        };
        let traversability = match self.channel_file(&self.options.traversability_folder, i)? {
            Some(path) => Some(read_traversability(&path, width, height)?),
            None => None,
        };
        let o = &self.options;
        Ok(RgbdFrame {
            width,
            height,
            rgb: image.into_raw(),
            depth,
            fx: o.fx,
            fy: o.fy,
            cx: o.cx,
            cy: o.cy,
            camera_to_world,
            labels,
            traversability,
            image_path,
        })
    }

    /// Scan `i`: the pixels with depth in `(0, max_depth]` (every `stride`-th row and
    /// column) in the optical frame, with the configured label channels.
    pub fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        let frame = self.frame(i)?;
        let pixels = valid_pixels(&frame, self.options.max_depth, self.options.stride);
        let o = &self.options;
        let points = pixels
            .iter()
            .map(|&p| optical_point(p % frame.width, p / frame.width, frame.depth[p], o.fx, o.fy, o.cx, o.cy))
            .collect();
        let mut scan = Scan::in_sensor_frame(points, frame.camera_to_world);
        scan.labels = frame.labels.map(|l| pixels.iter().map(|&p| l[p]).collect());
        scan.traversability = frame.traversability.map(|t| pixels.iter().map(|&p| t[p]).collect());
        Ok(scan)
    }

    /// Width, height and depth (0 where invalid) of frame `i`.
    fn depth(&self, i: usize) -> Result<(usize, usize, Vec<f32>), DatasetError> {
        let array = read_npy_f32(&self.depth_path(i))?;
        let depth = array.data.into_iter().map(|d| if d.is_finite() && d > 0.0 { d } else { 0.0 }).collect();
        Ok((array.width, array.height, depth))
    }

    /// `folder/NNNNNN.png` (or `.npy`); `None` when no folder is configured or it does
    /// not exist, an error when the folder exists without a file for the frame.
    fn channel_file(&self, folder: &Option<String>, i: usize) -> Result<Option<PathBuf>, DatasetError> {
        let Some(folder) = folder else { return Ok(None) };
        let folder = self.dir.join(folder);
        if !folder.is_dir() {
            return Ok(None);
        }
        let names = ["png", "npy"].map(|e| format!("{i:06}.{e}"));
        match names.iter().map(|n| folder.join(n)).find(|p| p.is_file()) {
            Some(path) => Ok(Some(path)),
            None => Err(DatasetError::invalid(
                &folder.join(&names[0]),
                format!("no label file for frame {i} (tried {})", names.join(", ")),
            )),
        }
    }

    fn check_index(&self, i: usize) -> Result<Transform, DatasetError> {
        self.pose(i).ok_or_else(|| DatasetError::ScanIndex { path: self.dir.clone(), index: i, len: self.len() })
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

/// Indices `v · width + u` of the pixels a scan keeps: every `stride`-th row and
/// column, depth in `(0, max_depth]`, in row-major order: the order of the
/// scan's points, and of `mlmap-frontend`'s back-projection of the same depth
/// image with the deeper pixels zeroed.
pub fn valid_pixels(frame: &RgbdFrame, max_depth: f32, stride: usize) -> Vec<usize> {
    valid_depth_pixels(&frame.depth, frame.width, frame.height, max_depth, stride)
}

/// [`valid_pixels`] of a bare `width × height` depth image.
pub fn valid_depth_pixels(depth: &[f32], width: usize, height: usize, max_depth: f32, stride: usize) -> Vec<usize> {
    let mut pixels = Vec::new();
    for v in (0..height).step_by(stride.max(1)) {
        for u in (0..width).step_by(stride.max(1)) {
            let d = depth[v * width + u];
            if d > 0.0 && d <= max_depth {
                pixels.push(v * width + u);
            }
        }
    }
    pixels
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
    std::fs::write(path, text).map_err(|e| DatasetError::io(path, e))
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
    std::fs::write(path, npy_bytes("<f4", (height, width), &data)).map_err(|e| DatasetError::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let trav = scan.traversability.as_ref().unwrap();
        assert!(trav[0].is_nan() && trav[1] == 0.0 && trav[2] == 1.0);
        assert_eq!(scan.to_map, Transform::from_translation([1.0, 0.0, 0.0]));
        assert_eq!(ScanSource::ground_truth(&rgbd, 1).unwrap().as_ref(), scan.labels.as_ref());
        let frame = rgbd.frame(0).unwrap();
        assert_eq!(valid_pixels(&frame, 10.0, 1).len(), 10);
        assert_eq!(valid_pixels(&frame, 10.0, 2), vec![2, 8, 10]);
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
