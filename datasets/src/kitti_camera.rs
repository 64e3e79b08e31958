//! KITTI camera sequences in MultiLayerMapping's layout (`format: kitti`, the
//! input of the original `kitti_node`; reference-behaviour.md §2.6):
//!
//! ```text
//! DIR/CameraTrajectory.txt         one line per frame: the row-major 3×4 [R | t], camera → world
//!                                  (camera axes: x right, y down, z forward), used as it is
//! DIR/depth_img/NNNNNN.png         16-bit depth, metres = value / depth_scaling
//! DIR/semantic_seg/NNNNNN.png      optional: 8-bit class ids, used as they are (no +1)
//! DIR/<traversability_img_folder>/NNNNNN.png   optional: 0/1 traversability
//! ```
//!
//! As the original: pixels with depth ≤ 0.1 m are dropped, and so are pixels
//! labelled 10 (Cityscapes sky) when there is a semantic folder; the frames are
//! `0..=scan_num` (the original's loop includes `scan_num`); a point is
//! `((u − cx)·d/fx, (v − cy)·d/fy, d)` in the camera frame, and the sensor
//! origin is the pose's translation.

use mlmap_core::TRAVERSABILITY;
use std::path::{Path, PathBuf};

use mlmap_core::{Scan, Transform};

use crate::error::DatasetError;
pub use crate::frame::MIN_DEPTH;
use crate::frame::{optical_point, read_depth_png, read_labels, read_traversability};
use crate::rgbd::read_poses;
use crate::source::ScanSource;

/// The trajectory file of a KITTI camera sequence.
pub const TRAJECTORY_FILE: &str = "CameraTrajectory.txt";
/// The label the original drops from both images (sky in Cityscapes ids).
pub const SKY: u32 = 10;

/// How to read a KITTI camera sequence (defaults: MultiLayerMapping's code defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct KittiCameraOptions {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    /// Depth image units per metre.
    pub depth_scaling: f64,
    /// Frames `0..=scan_num`; `None`: every line of the trajectory.
    pub scan_num: Option<usize>,
    pub semantic_folder: String,
    pub traversability_folder: String,
}

impl Default for KittiCameraOptions {
    fn default() -> Self {
        KittiCameraOptions {
            fx: 707.0912,
            fy: 707.0912,
            cx: 601.8873,
            cy: 183.1104,
            depth_scaling: 1000.0,
            scan_num: None,
            semantic_folder: "semantic_seg".into(),
            traversability_folder: "traversability_seg".into(),
        }
    }
}

/// An opened KITTI camera sequence.
#[derive(Clone, Debug)]
pub struct KittiCamera {
    dir: PathBuf,
    options: KittiCameraOptions,
    poses: Vec<Transform>,
}

impl KittiCamera {
    pub fn open(dir: impl AsRef<Path>, options: KittiCameraOptions) -> Result<Self, DatasetError> {
        let dir = dir.as_ref().to_path_buf();
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if ![options.depth_scaling, options.fx, options.fy].into_iter().all(positive) {
            return Err(DatasetError::invalid(&dir, format!("bad KITTI camera options {options:?}")));
        }
        let mut poses = read_poses(&dir.join(TRAJECTORY_FILE))?;
        if let Some(n) = options.scan_num {
            if n + 1 > poses.len() {
                return Err(DatasetError::invalid(
                    &dir.join(TRAJECTORY_FILE),
                    format!("scan_num {n} needs {} poses (frames 0..={n}), the file has {}", n + 1, poses.len()),
                ));
            }
            poses.truncate(n + 1);
        }
        Ok(KittiCamera { dir, options, poses })
    }

    fn image(&self, folder: &str, i: usize) -> PathBuf {
        self.dir.join(folder).join(format!("{i:06}.png"))
    }

    /// A label image of frame `i`, if its folder exists.
    fn channel(&self, folder: &str, i: usize) -> Option<PathBuf> {
        self.dir.join(folder).is_dir().then(|| self.image(folder, i))
    }
}

impl ScanSource for KittiCamera {
    fn len(&self) -> usize {
        self.poses.len()
    }

    fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        let pose = *self.poses.get(i).ok_or_else(|| DatasetError::ScanIndex {
            path: self.dir.clone(),
            index: i,
            len: self.poses.len(),
        })?;
        let o = &self.options;
        let depth_path = self.image("depth_img", i);
        let (w, h, depth) = read_depth_png(&depth_path, o.depth_scaling)?;
        let labels = match self.channel(&o.semantic_folder, i) {
            Some(p) => Some(read_labels(&p, w, h)?),
            None => None,
        };
        let traversability = match self.channel(&o.traversability_folder, i) {
            Some(p) => Some(read_traversability(&p, w, h)?),
            None => None,
        };
        let mut keep = Vec::new();
        for (p, &d) in depth.iter().enumerate() {
            // read_depth_png zeroes depth ≤ MIN_DEPTH, the original's drop.
            if d > 0.0 && labels.as_ref().is_none_or(|l| l[p] != SKY) {
                keep.push((p, d));
            }
        }
        let points = keep.iter().map(|&(p, d)| optical_point(p % w, p / w, d, o.fx, o.fy, o.cx, o.cy)).collect();
        let mut scan = Scan::in_sensor_frame(points, pose);
        scan.labels = labels.map(|l| keep.iter().map(|&(p, _)| l[p]).collect());
        scan.set_field(TRAVERSABILITY, traversability.map(|t| keep.iter().map(|&(p, _)| t[p]).collect()));
        Ok(scan)
    }

    fn describe(&self) -> String {
        format!("KITTI camera sequence {} ({} frames)", self.dir.display(), self.poses.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3×2 frame: depth 2 m except one pixel at 0.05 m, one labelled sky.
    fn sequence(dir: &Path) {
        std::fs::write(dir.join(TRAJECTORY_FILE), "1 0 0 5 0 1 0 6 0 0 1 7\n1 0 0 0 0 1 0 0 0 0 1 0\n").unwrap();
        for sub in ["depth_img", "semantic_seg", "traversability_seg"] {
            std::fs::create_dir(dir.join(sub)).unwrap();
        }
        let depth: Vec<u16> = vec![4000, 4000, 100, 4000, 4000, 4000]; // scaling 2000: 2 m, 0.05 m
        image::ImageBuffer::<image::Luma<u16>, _>::from_raw(3, 2, depth)
            .unwrap()
            .save(dir.join("depth_img/000000.png"))
            .unwrap();
        image::GrayImage::from_raw(3, 2, vec![2, 10, 3, 4, 5, 6])
            .unwrap()
            .save(dir.join("semantic_seg/000000.png"))
            .unwrap();
        image::GrayImage::from_raw(3, 2, vec![1, 0, 1, 0, 1, 8])
            .unwrap()
            .save(dir.join("traversability_seg/000000.png"))
            .unwrap();
    }

    #[test]
    fn depth_labels_and_the_original_drops() {
        let dir = tempfile::tempdir().unwrap();
        sequence(dir.path());
        let options = KittiCameraOptions {
            fx: 2.0,
            fy: 2.0,
            cx: 1.0,
            cy: 0.5,
            depth_scaling: 2000.0,
            scan_num: Some(0),
            ..Default::default()
        };
        let seq = KittiCamera::open(dir.path(), options.clone()).unwrap();
        assert_eq!(seq.len(), 1, "frames 0..=scan_num");
        let scan = seq.scan(0).unwrap();
        // Pixel 1 is sky and pixel 2 too near: four points are left.
        assert_eq!(scan.labels, Some(vec![2, 4, 5, 6]));
        assert_eq!(scan.field(TRAVERSABILITY).unwrap()[..3], [1.0, 0.0, 1.0]);
        assert!(scan.field(TRAVERSABILITY).unwrap()[3].is_nan());
        // Pixel (0, 0) at 2 m: ((0 - 1)·2/2, (0 - 0.5)·2/2, 2).
        assert_eq!(scan.points[0], [-1.0, -0.5, 2.0]);
        assert_eq!(scan.origin, [5.0, 6.0, 7.0]);

        let too_many = KittiCameraOptions { scan_num: Some(2), ..options };
        let e = KittiCamera::open(dir.path(), too_many).unwrap_err().to_string();
        assert!(e.contains("scan_num 2 needs 3 poses"), "{e}");
        std::fs::remove_file(dir.path().join("depth_img/000000.png")).unwrap();
        assert!(seq.scan(0).unwrap_err().to_string().contains("000000.png"));
    }
}
