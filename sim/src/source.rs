//! The synthetic world as a dataset, like the file-based ones: a
//! [`ScanSource`] of LiDAR sweeps (scans carry the simulated network's labels,
//! ground truth the exact classes), a [`CameraSource`] of its RGB-D frames
//! ([`SyntheticCamera`]: a front end can label them with a network, `model:`),
//! and [`WorldTruth`] for the voxel and reprojection protocols.

use std::path::PathBuf;

use mlmap_core::Scan;
use mlmap_datasets::{CameraSource, DatasetError, RgbdFrame, ScanSource, SurfaceSample, TruthFrame, WorldTruth};

use super::camera::traversability_channel;
use super::world::SyntheticWorld;

impl SyntheticWorld {
    fn index_error(&self, index: usize) -> DatasetError {
        DatasetError::ScanIndex {
            path: PathBuf::from(format!("synthetic world (seed {})", self.config().seed)),
            index,
            len: self.len(),
        }
    }

    fn check_index(&self, i: usize) -> Result<(), DatasetError> {
        if i >= self.len() {
            return Err(self.index_error(i));
        }
        Ok(())
    }
}

impl ScanSource for SyntheticWorld {
    fn len(&self) -> usize {
        SyntheticWorld::len(self)
    }

    fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        self.check_index(i)?;
        Ok(self.lidar(i).scan)
    }

    fn ground_truth(&self, i: usize) -> Result<Option<Vec<u32>>, DatasetError> {
        self.check_index(i)?;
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

impl WorldTruth for SyntheticWorld {
    fn surface_samples(&self, spacing: f64) -> Vec<SurfaceSample> {
        SyntheticWorld::surface_samples(self, spacing).iter().map(|(p, t)| t.sample_at(*p)).collect()
    }

    fn truth_frames(&self) -> usize {
        self.len()
    }

    fn truth_frame(&self, i: usize) -> Result<TruthFrame, DatasetError> {
        self.check_index(i)?;
        Ok(self.camera(i).truth_frame())
    }
}

/// The synthetic world seen by its RGB-D camera. Frames carry the exact truth
/// as label channels (the ground truth of a network's labels); scans are the
/// frames' every `stride`-th pixel with depth, labelled by the simulated network.
pub struct SyntheticCamera {
    world: SyntheticWorld,
    stride: usize,
}

impl SyntheticCamera {
    /// # Panics
    /// If `stride` is 0.
    pub fn new(world: SyntheticWorld, stride: usize) -> Self {
        assert!(stride > 0, "SyntheticCamera: stride must be at least 1");
        SyntheticCamera { world, stride }
    }
}

impl ScanSource for SyntheticCamera {
    fn len(&self) -> usize {
        self.world.len()
    }

    fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        self.world.check_index(i)?;
        let camera = self.world.camera(i);
        let predicted = RgbdFrame {
            labels: Some(camera.pred_class.iter().map(|&c| c as u32).collect()),
            traversability: Some(traversability_channel(&camera.pred_traversable)),
            ..camera.rgbd
        };
        Ok(predicted.scan(self.max_depth(), self.stride))
    }

    fn ground_truth(&self, i: usize) -> Result<Option<Vec<u32>>, DatasetError> {
        Ok(self.frame(i)?.scan(self.max_depth(), self.stride).labels)
    }

    fn describe(&self) -> String {
        let c = &self.world.config().camera;
        format!(
            "synthetic world (seed {}) camera: {} frames of {} x {} pixels to {} m, stride {}",
            self.world.config().seed,
            self.len(),
            c.width,
            c.height,
            c.max_depth,
            self.stride
        )
    }
}

impl CameraSource for SyntheticCamera {
    fn frame(&self, i: usize) -> Result<RgbdFrame, DatasetError> {
        self.world.check_index(i)?;
        Ok(self.world.camera(i).with_truth())
    }

    /// No limit: the render already leaves pixels beyond the camera's range
    /// without depth, and depth noise may put a surface just past it.
    fn max_depth(&self) -> f32 {
        f32::INFINITY
    }

    fn stride(&self) -> usize {
        self.stride
    }
}
