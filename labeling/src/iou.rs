//! Intersection over union of traversability label images.
//!
//! Labels are 0 (untraversable), 1 (traversable) and anything else (255 by
//! convention) for unknown. **Only pixels where both the prediction and the
//! ground truth are known (0 or 1) are counted**; a pixel unknown in either
//! image is ignored. Counts are pooled over all frames added, so the IoUs are
//! dataset-level, not averages of per-frame IoUs.
//!
//! For class `c`: `IoU_c = TP_c / (TP_c + FP_c + FN_c)`; undefined (`None`)
//! when the class occurs in neither image. The mean IoU averages the defined
//! class IoUs.

use crate::error::{require_len, Result};

/// Pooled 2×2 confusion counts (`counts[truth][prediction]`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TraversabilityIou {
    counts: [[u64; 2]; 2],
}

impl TraversabilityIou {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one frame; the two images must have the same number of pixels.
    pub fn add_frame(&mut self, predicted: &[u8], ground_truth: &[u8]) -> Result<()> {
        require_len("ground-truth label image", predicted.len(), ground_truth.len())?;
        for (&p, &t) in predicted.iter().zip(ground_truth) {
            if p <= 1 && t <= 1 {
                self.counts[t as usize][p as usize] += 1;
            }
        }
        Ok(())
    }

    /// Adds the counts of another accumulator (e.g. from another thread).
    pub fn merge(&mut self, other: &TraversabilityIou) {
        for t in 0..2 {
            for p in 0..2 {
                self.counts[t][p] += other.counts[t][p];
            }
        }
    }

    /// `counts[truth][prediction]` over the pixels known in both images.
    pub fn confusion(&self) -> [[u64; 2]; 2] {
        self.counts
    }

    /// Number of pixels counted (known in both images).
    pub fn evaluated_pixels(&self) -> u64 {
        self.counts.iter().flatten().sum()
    }

    /// IoU of label 0.
    pub fn untraversable_iou(&self) -> Option<f64> {
        self.class_iou(0)
    }

    /// IoU of label 1.
    pub fn traversable_iou(&self) -> Option<f64> {
        self.class_iou(1)
    }

    /// Mean of the defined class IoUs.
    pub fn mean_iou(&self) -> Option<f64> {
        let defined: Vec<f64> = [self.class_iou(0), self.class_iou(1)].into_iter().flatten().collect();
        (!defined.is_empty()).then(|| defined.iter().sum::<f64>() / defined.len() as f64)
    }

    /// Fraction of counted pixels whose prediction equals the truth.
    pub fn pixel_accuracy(&self) -> Option<f64> {
        let total = self.evaluated_pixels();
        (total > 0).then(|| (self.counts[0][0] + self.counts[1][1]) as f64 / total as f64)
    }

    fn class_iou(&self, c: usize) -> Option<f64> {
        let other = 1 - c;
        let tp = self.counts[c][c];
        let false_negative = self.counts[c][other];
        let false_positive = self.counts[other][c];
        let union = tp + false_negative + false_positive;
        (union > 0).then(|| tp as f64 / union as f64)
    }
}
