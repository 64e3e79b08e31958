//! The seam between datasets and the mapper: anything that yields scans by index.

use std::path::PathBuf;

use mlmap_core::{Scan, Transform};

use crate::error::DatasetError;
use crate::kitti::SemanticKitti;
use crate::pcd_sequence::PcdSequence;

/// A sequence of scans, read on demand (so readers can be shared between threads).
pub trait ScanSource: Send + Sync {
    /// Number of scans; valid indices are `0..len()`.
    fn len(&self) -> usize;

    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn scan(&self, i: usize) -> Result<Scan, DatasetError>;

    /// Ground-truth class ids of scan `i`, one per point, where the dataset has them.
    fn ground_truth(&self, _i: usize) -> Result<Option<Vec<u32>>, DatasetError> {
        Ok(None)
    }

    /// One line for logs and summaries: what is read from where.
    fn describe(&self) -> String;
}

/// One frame of an RGB-D camera dataset: the image, its depth, the pinhole
/// intrinsics, the pose and the per-pixel label channels the dataset has.
/// Images are row-major, `width × height`; pixel `(u, v)` looks along
/// `((u - cx)/fx, (v - cy)/fy, 1)` in the optical frame (x right, y down, z forward).
#[derive(Clone, Debug)]
pub struct RgbdFrame {
    pub width: usize,
    pub height: usize,
    /// 3 bytes (R, G, B) per pixel.
    pub rgb: Vec<u8>,
    /// Depth along the optical axis in metres; 0 where invalid.
    pub depth: Vec<f32>,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    /// Optical frame → map frame.
    pub camera_to_world: Transform,
    /// Class id per pixel (0 = unlabelled), when the dataset has a label folder.
    pub labels: Option<Vec<u32>>,
    /// Traversability per pixel (0, 1, `NaN` = unknown), when the dataset has one.
    pub traversability: Option<Vec<f32>>,
    /// The RGB file (for messages).
    pub image_path: PathBuf,
}

/// Pixel `(u, v)` at depth `d` (along the optical axis) as a point in the optical
/// frame (x right, y down, z forward) of a pinhole camera: `((u − cx)·d/fx, (v − cy)·d/fy, d)`.
pub fn optical_point(u: usize, v: usize, d: f32, fx: f64, fy: f64, cx: f64, cy: f64) -> [f32; 3] {
    let z = d as f64;
    [((u as f64 - cx) * z / fx) as f32, ((v as f64 - cy) * z / fy) as f32, d]
}

/// A [`ScanSource`] whose scans come from RGB-D frames: a front end can read
/// the frames, label them itself (e.g. with a segmentation network) and
/// back-project them with the same pixel rule as the reader's own scans.
pub trait CameraSource: ScanSource {
    fn frame(&self, i: usize) -> Result<RgbdFrame, DatasetError>;

    /// Pixels deeper than this (metres) are not back-projected.
    fn max_depth(&self) -> f32;

    /// Every `stride`-th row and column is back-projected.
    fn stride(&self) -> usize;
}

impl ScanSource for PcdSequence {
    fn len(&self) -> usize {
        PcdSequence::len(self)
    }

    fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        PcdSequence::scan(self, i)
    }

    fn describe(&self) -> String {
        PcdSequence::describe(self)
    }
}

impl ScanSource for SemanticKitti {
    fn len(&self) -> usize {
        SemanticKitti::len(self)
    }

    fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        SemanticKitti::scan(self, i)
    }

    fn ground_truth(&self, i: usize) -> Result<Option<Vec<u32>>, DatasetError> {
        match self.options().ground_truth_labels {
            Some(_) => SemanticKitti::ground_truth(self, i).map(Some),
            None => Ok(None),
        }
    }

    fn describe(&self) -> String {
        let options = self.options();
        let folder = |prefix: &Option<String>| prefix.as_deref().map_or("none".to_string(), |p| format!("{p}/"));
        format!(
            "SemanticKITTI sequence {}: {} scans, input labels {}, ground truth {}, {} classes ({})",
            self.dir().display(),
            self.len(),
            folder(&options.input_labels),
            folder(&options.ground_truth_labels),
            options.label_set.num_classes(),
            options.label_set.name,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kitti::SemanticKittiOptions;
    use crate::test_data::shared_data;

    fn first_scan_sizes(source: &dyn ScanSource) -> (usize, usize, Option<usize>) {
        let scan = source.scan(0).expect("scan 0");
        let truth = source.ground_truth(0).expect("ground truth reads");
        (source.len(), scan.len(), truth.map(|t| t.len()))
    }

    #[test]
    fn both_readers_serve_as_scan_sources() {
        let Some(data) = shared_data() else { return };
        let toy = PcdSequence::new(data.join("la3dm-sim/sim_unstructured_annotated"), "sim_unstructured_annotated", 12);
        let (len, points, truth) = first_scan_sizes(&toy);
        assert_eq!((len, truth), (12, None));
        assert!((3203..=3500).contains(&points));
        assert!(toy.describe().contains("sim_unstructured_annotated_1..=12.pcd"), "{}", toy.describe());

        let kitti = SemanticKitti::open(data.join("semantickitti/sequences/08"), SemanticKittiOptions::default())
            .expect("opens");
        assert_eq!(first_scan_sizes(&kitti), (10, 123_389, Some(123_389)));
        assert!(kitti.describe().contains("10 scans"), "{}", kitti.describe());

        let sources: Vec<Box<dyn ScanSource>> = vec![Box::new(toy), Box::new(kitti)];
        assert!(sources.iter().all(|s| !s.is_empty()));
    }
}
