//! Camera datasets labelled by the segmentation network: the dataset key
//! `model: net.onnx` (relative to the dataset file, like `dir`).
//!
//! For every frame of a [`CameraSource`] (TartanAir, RGB-D folders) the network
//! ([`mlmap_frontend::Segmenter`]) segments the RGB image; the frame's depth,
//! intrinsics and pose turn it into a labelled scan
//! ([`mlmap_frontend::backproject`]): per-point arg-max class in `labels`,
//! P(traversable) in `traversability`. The pixels are the reader's own (every
//! `stride`-th row and column, depth in `(0, max_range]`), so the dataset's label
//! folders, when it has them, become the ground truth of the same points
//! ([`ScanSource::ground_truth`]) and `mlmap eval points` scores the network's map.
//!
//! The wrapping lives here, not in `mlmap-datasets`, so that the readers never
//! depend on onnxruntime.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::error::Result;
use mlmap_core::Scan;
use mlmap_datasets::{CameraSource, DatasetError, RgbImage, RgbdFrame, ScanSource};
use mlmap_frontend::{backproject, Intrinsics, Segmentation, Segmenter};

/// A camera dataset whose labels and traversability come from the network.
pub struct SegmentedSource {
    inner: Box<dyn CameraSource>,
    segmenter: Mutex<Segmenter>,
    model: PathBuf,
}

impl SegmentedSource {
    /// Loads `model` (with `threads` onnxruntime threads, 0 = its default) for `inner`.
    pub fn new(inner: Box<dyn CameraSource>, model: &Path, threads: usize) -> Result<Self> {
        let segmenter = Segmenter::load(model, threads)?;
        Ok(SegmentedSource { inner, segmenter: Mutex::new(segmenter), model: model.to_path_buf() })
    }

    /// Frame `i` and the network's segmentation of its image.
    pub fn segment(&self, i: usize) -> Result<(RgbdFrame, Segmentation), DatasetError> {
        let frame = self.inner.frame(i)?;
        let mut segmenter = self.segmenter.lock().unwrap_or_else(|e| e.into_inner());
        let segmentation = segmenter
            .segment(&frame.rgb, frame.width, frame.height)
            .map_err(|e| DatasetError::Invalid { path: frame.image_path.clone(), message: e.to_string() })?;
        Ok((frame, segmentation))
    }
}

/// The labelled scan of a segmented frame: the pixels of [`RgbdFrame::valid_pixels`].
pub fn labelled_scan(
    frame: &RgbdFrame,
    segmentation: &Segmentation,
    max_depth: f32,
    stride: usize,
) -> Result<Scan, DatasetError> {
    let depth: Vec<f32> = frame.depth.iter().map(|&d| if d > 0.0 && d <= max_depth { d } else { 0.0 }).collect();
    let intrinsics = Intrinsics { fx: frame.fx, fy: frame.fy, cx: frame.cx, cy: frame.cy };
    backproject(segmentation, &depth, intrinsics, frame.camera_to_world, stride)
        .map_err(|e| DatasetError::Invalid { path: frame.image_path.clone(), message: e.to_string() })
}

impl ScanSource for SegmentedSource {
    fn len(&self) -> usize {
        self.inner.len()
    }

    fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        let (frame, segmentation) = self.segment(i)?;
        labelled_scan(&frame, &segmentation, self.inner.max_depth(), self.inner.stride())
    }

    /// The dataset's own labels at the scan's pixels, when it has a label folder.
    fn ground_truth(&self, i: usize) -> Result<Option<Vec<u32>>, DatasetError> {
        let frame = self.inner.frame(i)?;
        let Some(labels) = &frame.labels else { return Ok(None) };
        let pixels = frame.valid_pixels(self.inner.max_depth(), self.inner.stride());
        Ok(Some(pixels.iter().map(|&p| labels[p]).collect()))
    }

    fn rgb(&self, i: usize) -> Result<Option<RgbImage>, DatasetError> {
        self.inner.rgb(i)
    }

    fn describe(&self) -> String {
        format!("{} (labelled by the network {})", self.inner.describe(), self.model.display())
    }
}
