//! The synthetic world as a [`ScanSource`], like the file-based datasets:
//! scans carry the simulated network's labels, ground truth the exact classes.

use std::path::PathBuf;

use mlmap_core::Scan;

use super::world::SyntheticWorld;
use mlmap_datasets::DatasetError;
use mlmap_datasets::ScanSource;

impl SyntheticWorld {
    fn index_error(&self, index: usize) -> DatasetError {
        DatasetError::ScanIndex {
            path: PathBuf::from(format!("synthetic world (seed {})", self.config().seed)),
            index,
            len: self.len(),
        }
    }
}

impl ScanSource for SyntheticWorld {
    fn len(&self) -> usize {
        SyntheticWorld::len(self)
    }

    fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        if i >= self.len() {
            return Err(self.index_error(i));
        }
        Ok(self.lidar(i).scan)
    }

    fn ground_truth(&self, i: usize) -> Result<Option<Vec<u32>>, DatasetError> {
        if i >= self.len() {
            return Err(self.index_error(i));
        }
        Ok(Some(self.lidar(i).truth.iter().map(|t| t.class).collect()))
    }

    fn describe(&self) -> String {
        let c = self.config();
        format!(
            "synthetic world: seed {}, {} x {} m, {} scans, LiDAR {} x {} to {} m, network accuracy {} (semantic) / {} (traversability)",
            c.seed,
            c.size[0],
            c.size[1],
            self.len(),
            c.lidar.beams,
            c.lidar.azimuth_steps,
            c.lidar.max_range,
            c.network.semantic_accuracy,
            c.network.traversability_accuracy
        )
    }
}
