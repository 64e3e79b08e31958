//! A pooled confusion matrix of class ids and the scores read from it.

/// `counts[gt][pred]` over `k` classes; ground-truth class 0 (unlabelled) is
/// never counted, predictions past the last class count as the last class.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Confusion {
    k: usize,
    counts: Vec<u64>,
}

impl Confusion {
    pub fn new(k: usize) -> Self {
        Confusion { k, counts: vec![0; k * k] }
    }

    pub fn add(&mut self, gt: u32, pred: u32) {
        let (g, p) = (gt as usize, (pred as usize).min(self.k - 1));
        if g != 0 && g < self.k {
            self.counts[g * self.k + p] += 1;
        }
    }

    pub fn merge(mut self, o: &Confusion) -> Self {
        for (a, b) in self.counts.iter_mut().zip(&o.counts) {
            *a += b;
        }
        self
    }

    /// Number of classes (rows and columns).
    pub fn classes(&self) -> usize {
        self.k
    }

    pub fn at(&self, g: usize, p: usize) -> u64 {
        self.counts[g * self.k + p]
    }

    /// Rows by ground truth, columns by prediction (row 0 stays zero).
    pub fn rows(&self) -> Vec<Vec<u64>> {
        self.counts.chunks(self.k).map(<[u64]>::to_vec).collect()
    }

    pub fn gt_count(&self, c: usize) -> u64 {
        (0..self.k).map(|p| self.at(c, p)).sum()
    }

    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// IoU of class `c` in percent: a prediction of 0 (free or unknown) is a
    /// miss, and no point of ground truth 0 is a false positive.
    pub fn iou(&self, c: usize) -> f64 {
        let tp = self.at(c, c);
        let fnn = self.gt_count(c) - tp;
        let fp: u64 = (1..self.k).filter(|&g| g != c).map(|g| self.at(g, c)).sum();
        let d = tp + fp + fnn;
        if d == 0 {
            0.0
        } else {
            100.0 * tp as f64 / d as f64
        }
    }

    /// Mean IoU over the classes `1..k` present in the ground truth.
    pub fn miou(&self) -> f64 {
        self.miou_over(1)
    }

    /// Mean IoU over the classes with at least `min_points` ground-truth points.
    pub fn miou_over(&self, min_points: u64) -> f64 {
        let present: Vec<usize> = (1..self.k).filter(|&c| self.gt_count(c) >= min_points.max(1)).collect();
        if present.is_empty() {
            return 0.0;
        }
        present.iter().map(|&c| self.iou(c)).sum::<f64>() / present.len() as f64
    }

    pub fn accuracy(&self) -> f64 {
        let right: u64 = (1..self.k).map(|c| self.at(c, c)).sum();
        match self.total() {
            0 => 0.0,
            total => 100.0 * right as f64 / total as f64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iou_counts_zero_predictions_as_misses_and_ignores_gt_zero() {
        let mut c = Confusion::new(3);
        c.add(1, 1);
        c.add(1, 0);
        c.add(2, 1);
        c.add(2, 2);
        c.add(0, 2);
        assert!((c.iou(1) - 100.0 / 3.0).abs() < 1e-9); // tp 1, fn 1, fp 1
        assert!((c.iou(2) - 50.0).abs() < 1e-9);
        assert!((c.miou() - (100.0 / 3.0 + 50.0) / 2.0).abs() < 1e-9);
        assert_eq!(c.accuracy(), 50.0);
        assert_eq!(c.rows(), vec![vec![0, 0, 0], vec![1, 1, 0], vec![0, 1, 1]]);
    }

    #[test]
    fn the_second_mean_leaves_out_classes_with_few_points() {
        let mut c = Confusion::new(3);
        for _ in 0..3 {
            c.add(1, 1);
        }
        c.add(2, 0);
        assert_eq!(c.miou(), 50.0);
        assert_eq!(c.miou_over(2), 100.0);
        assert_eq!(c.miou_over(4), 0.0, "no class has 4 points");
    }
}
