//! Binary (untraversable / traversable) confusion and IoU.

use serde::Serialize;

/// Pooled counts `[gt][pred]` for classes 0 = untraversable, 1 = traversable.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BinaryIou {
    pub counts: [[u64; 2]; 2],
}

/// One row of the paper's table, in percent.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct IouRow {
    pub untraversable_iou: f64,
    pub traversable_iou: f64,
    pub mean_iou: f64,
}

impl BinaryIou {
    pub fn add(&mut self, gt: bool, pred: bool) {
        self.counts[gt as usize][pred as usize] += 1;
    }

    pub fn merge(mut self, o: &BinaryIou) -> Self {
        for g in 0..2 {
            for p in 0..2 {
                self.counts[g][p] += o.counts[g][p];
            }
        }
        self
    }

    pub fn total(&self) -> u64 {
        self.counts.iter().flatten().sum()
    }

    fn iou(&self, c: usize) -> f64 {
        let tp = self.counts[c][c];
        let d = tp + self.counts[c][1 - c] + self.counts[1 - c][c];
        if d == 0 {
            0.0
        } else {
            100.0 * tp as f64 / d as f64
        }
    }

    pub fn row(&self) -> IouRow {
        let (u, t) = (self.iou(0), self.iou(1));
        IouRow { untraversable_iou: u, traversable_iou: t, mean_iou: (u + t) / 2.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iou_per_class_and_mean() {
        let mut c = BinaryIou::default();
        for _ in 0..3 {
            c.add(true, true);
        }
        c.add(true, false);
        c.add(false, false);
        let r = c.row();
        assert!((r.traversable_iou - 75.0).abs() < 1e-9);
        assert!((r.untraversable_iou - 50.0).abs() < 1e-9);
        assert!((r.mean_iou - 62.5).abs() < 1e-9);
    }
}
