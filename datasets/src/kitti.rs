//! SemanticKITTI / KITTI odometry sequences.
//!
//! A sequence folder holds `velodyne/NNNNNN.bin`, label folders
//! `<prefix>/NNNNNN.label`, `poses.txt` (camera pose `P_i` per scan) and
//! `calib.txt` (`Tr`, velodyne → camera). Scan `i` keeps its points in the
//! velodyne frame with `to_map = P_i · Tr` (composed in `f64`), so its origin
//! is the LiDAR centre in the world. Labels are mapped from raw ids to class
//! ids by the sequence's [`LabelSet`].

mod poses;
mod records;

use std::path::{Path, PathBuf};

use mlmap_core::{Scan, Transform};

use crate::error::DatasetError;
use crate::labels::LabelSet;
use poses::{read_poses, read_velodyne_to_camera};
use records::{read_raw_labels, read_velodyne, velodyne_point_count};

/// How to read a sequence.
#[derive(Clone, Debug)]
pub struct SemanticKittiOptions {
    /// Label folder whose labels go into [`Scan::labels`] (the mapper's input);
    /// `None` gives scans without labels (plain KITTI odometry).
    pub input_labels: Option<String>,
    /// Label folder with the ground truth for evaluation.
    pub ground_truth_labels: Option<String>,
    /// Scans `0..scan_num`; `None` means every `.bin` file of the point folder.
    pub scan_num: Option<usize>,
    pub label_set: LabelSet,
    /// Folder of the `NNNNNN.bin` point files (the original's `input_data_prefix`).
    pub points_folder: String,
    /// The pose file, one `P_i` per line (the original's `lidar_pose_file`).
    pub poses_file: String,
    /// How the ground truth's raw ids become classes, where it differs from
    /// `label_set` (an evaluation map, [`LabelSet::for_evaluation`]).
    pub ground_truth_label_set: Option<LabelSet>,
}

impl Default for SemanticKittiOptions {
    /// Network predictions as input, `labels/` as ground truth, all scans, SemanticKITTI classes.
    fn default() -> Self {
        SemanticKittiOptions {
            input_labels: Some("predictions".to_string()),
            ground_truth_labels: Some("labels".to_string()),
            scan_num: None,
            label_set: LabelSet::semantickitti(),
            points_folder: "velodyne".to_string(),
            poses_file: "poses.txt".to_string(),
            ground_truth_label_set: None,
        }
    }
}

/// An opened sequence: calibration and poses are read up front, scans on demand.
#[derive(Clone, Debug)]
pub struct SemanticKitti {
    dir: PathBuf,
    options: SemanticKittiOptions,
    velodyne_to_camera: Transform,
    /// `P_i · Tr` for every scan.
    to_map: Vec<Transform>,
}

impl SemanticKitti {
    /// Opens `sequence_dir` (e.g. `.../sequences/08`). Fails if `calib.txt` has
    /// no valid `Tr:` line or `poses.txt` lacks a line for one of the scans.
    pub fn open(sequence_dir: impl AsRef<Path>, options: SemanticKittiOptions) -> Result<Self, DatasetError> {
        let dir = sequence_dir.as_ref().to_path_buf();
        let len = match options.scan_num {
            Some(n) => n,
            None => count_velodyne_files(&dir.join(&options.points_folder))?,
        };
        let velodyne_to_camera = read_velodyne_to_camera(&dir.join("calib.txt"))?;
        let to_map = read_poses(&dir.join(&options.poses_file), len)?
            .iter()
            .map(|camera_pose| camera_pose.compose(&velodyne_to_camera))
            .collect();
        Ok(SemanticKitti { dir, options, velodyne_to_camera, to_map })
    }

    pub fn len(&self) -> usize {
        self.to_map.len()
    }

    pub fn is_empty(&self) -> bool {
        self.to_map.is_empty()
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn options(&self) -> &SemanticKittiOptions {
        &self.options
    }

    pub fn label_set(&self) -> &LabelSet {
        &self.options.label_set
    }

    /// `Tr` from `calib.txt`.
    pub fn velodyne_to_camera(&self) -> Transform {
        self.velodyne_to_camera
    }

    /// Velodyne frame → world for scan `i` (`P_i · Tr`).
    pub fn to_map(&self, i: usize) -> Option<Transform> {
        self.to_map.get(i).copied()
    }

    pub fn velodyne_path(&self, i: usize) -> PathBuf {
        self.dir.join(&self.options.points_folder).join(format!("{i:06}.bin"))
    }

    pub fn label_path(&self, prefix: &str, i: usize) -> PathBuf {
        self.dir.join(prefix).join(format!("{i:06}.label"))
    }

    /// Scan `i`: velodyne-frame points, `to_map`, `remission` as a field, and
    /// class ids from the input label folder when one is configured.
    pub fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        let to_map = self.check_index(i)?;
        let (points, remission) = read_velodyne(&self.velodyne_path(i))?;
        let labels = match &self.options.input_labels {
            Some(prefix) => Some(self.class_ids(prefix, i, points.len(), &self.options.label_set)?),
            None => None,
        };
        let mut scan = Scan::in_sensor_frame(points, to_map);
        scan.labels = labels;
        scan.fields.insert("remission".to_string(), remission);
        Ok(scan)
    }

    /// Ground-truth class ids of scan `i`, one per point.
    pub fn ground_truth(&self, i: usize) -> Result<Vec<u32>, DatasetError> {
        let Some(prefix) = &self.options.ground_truth_labels else {
            return Err(DatasetError::invalid(&self.dir, "no ground-truth label folder is configured"));
        };
        let set = self.options.ground_truth_label_set.as_ref().unwrap_or(&self.options.label_set);
        self.labels_as(prefix, i, set)
    }

    /// Class ids of scan `i` from any label folder of the sequence.
    pub fn labels(&self, prefix: &str, i: usize) -> Result<Vec<u32>, DatasetError> {
        self.labels_as(prefix, i, &self.options.label_set)
    }

    fn labels_as(&self, prefix: &str, i: usize, set: &LabelSet) -> Result<Vec<u32>, DatasetError> {
        self.check_index(i)?;
        let velodyne = self.velodyne_path(i);
        let size = std::fs::metadata(&velodyne).map_err(|e| DatasetError::io(&velodyne, e))?.len();
        self.class_ids(prefix, i, velodyne_point_count(&velodyne, size)?, set)
    }

    /// The `points` raw labels of scan `i` in folder `prefix`, as classes of `set`.
    fn class_ids(&self, prefix: &str, i: usize, points: usize, set: &LabelSet) -> Result<Vec<u32>, DatasetError> {
        let raw = read_raw_labels(&self.label_path(prefix, i), points)?;
        Ok(raw.into_iter().map(|id| set.map_raw(id)).collect())
    }

    fn check_index(&self, i: usize) -> Result<Transform, DatasetError> {
        self.to_map(i).ok_or_else(|| DatasetError::ScanIndex { path: self.dir.clone(), index: i, len: self.len() })
    }
}

fn count_velodyne_files(dir: &Path) -> Result<usize, DatasetError> {
    let entries = std::fs::read_dir(dir).map_err(|e| DatasetError::io(dir, e))?;
    let mut count = 0;
    for entry in entries {
        let path = entry.map_err(|e| DatasetError::io(dir, e))?.path();
        if path.extension().is_some_and(|ext| ext == "bin") {
            count += 1;
        }
    }
    Ok(count)
}

#[cfg(test)]
mod tests;
