//! The seam between datasets and the mapper: anything that yields scans by index.

use mlmap_core::Scan;

use crate::error::DatasetError;
use crate::frame::{RgbImage, RgbdFrame};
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

    /// The camera image of scan `i` (8-bit RGB), where the dataset has one:
    /// what the original `tartanair_node` publishes on `/rgb_image`.
    fn rgb(&self, _i: usize) -> Result<Option<RgbImage>, DatasetError> {
        Ok(None)
    }

    /// One line for logs and summaries: what is read from where.
    fn describe(&self) -> String;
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
