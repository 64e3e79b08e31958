//! Voxel-grid downsampling: centroid position, majority label (ties to the
//! smallest id), mean of float channels over their valid (non-NaN) values.

use std::collections::BTreeMap;

use rayon::prelude::*;

use crate::error::{MapError, Result};
use crate::geometry::floor_i64;
use crate::radix::group_by_key;

const VOXEL_LIMIT: i64 = 1 << 20;

/// Points with their per-point channels, as fed to the layers.
#[derive(Clone, Debug, Default)]
pub struct PointCloud {
    pub positions: Vec<[f32; 3]>,
    pub labels: Option<Vec<u32>>,
    /// Float channels by name (see [`crate::scan::TRAVERSABILITY`]).
    pub fields: BTreeMap<String, Vec<f32>>,
}

impl PointCloud {
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
}

/// The voxel of a point, or [`OUTSIDE`] beyond ±2^20 voxels (the dense key must fit 63 bits).
fn voxel_coord(p: [f32; 3], leaf: f64) -> [i32; 3] {
    let m = p.map(|v| floor_i64(v as f64 / leaf));
    if m.iter().all(|m| m.unsigned_abs() < VOXEL_LIMIT as u64) {
        m.map(|m| m as i32)
    } else {
        OUTSIDE
    }
}

/// Marks a point whose voxel is beyond the key range.
const OUTSIDE: [i32; 3] = [i32::MIN; 3];

fn min3(a: [i32; 3], b: [i32; 3]) -> [i32; 3] {
    std::array::from_fn(|i| a[i].min(b[i]))
}

fn max3(a: [i32; 3], b: [i32; 3]) -> [i32; 3] {
    std::array::from_fn(|i| a[i].max(b[i]))
}

/// Majority label of a voxel without allocating for the usual small voxels.
fn majority_of(labels: &[u32], members: &[u32]) -> u32 {
    let mut small = [0u32; 32];
    if members.len() <= small.len() {
        let v = &mut small[..members.len()];
        for (d, &m) in v.iter_mut().zip(members) {
            *d = labels[m as usize];
        }
        majority(v)
    } else {
        let mut v: Vec<u32> = members.iter().map(|&m| labels[m as usize]).collect();
        majority(&mut v)
    }
}

fn majority(labels: &mut [u32]) -> u32 {
    labels.sort_unstable();
    let (mut best, mut best_n) = (labels[0], 0usize);
    let mut i = 0;
    while i < labels.len() {
        let j = labels[i..].iter().position(|&l| l != labels[i]).map_or(labels.len(), |k| i + k);
        if j - i > best_n {
            best = labels[i];
            best_n = j - i;
        }
        i = j;
    }
    best
}

fn mean_of_valid(values: &[f32], members: &[u32]) -> f32 {
    let (mut sum, mut n) = (0.0f64, 0u32);
    for &m in members {
        let v = values[m as usize];
        if !v.is_nan() {
            sum += v as f64;
            n += 1;
        }
    }
    if n == 0 {
        f32::NAN
    } else {
        (sum / n as f64) as f32
    }
}

/// Downsamples `cloud` with voxels of edge `leaf` anchored at the origin
/// (voxel = `floor(p / leaf)`). With `leaf ≤ 0` every point is its own voxel.
/// Output voxels are ordered by voxel coordinate, so the result does not
/// depend on the thread count.
pub fn downsample(cloud: &PointCloud, leaf: f64) -> Result<PointCloud> {
    if leaf <= 0.0 {
        return Ok(cloud.clone());
    }
    let cells: Vec<[i32; 3]> = cloud.positions.par_iter().map(|&p| voxel_coord(p, leaf)).collect();
    // Dense keys over the scan's voxel bounding box, in (x, y, z) order, then a linear-time sort.
    let (lo, hi) = cells
        .par_iter()
        .fold(|| ([i32::MAX; 3], [i32::MIN; 3]), |(lo, hi), c| (min3(lo, *c), max3(hi, *c)))
        .reduce(|| ([i32::MAX; 3], [i32::MIN; 3]), |(l1, h1), (l2, h2)| (min3(l1, l2), max3(h1, h2)));
    // Only an OUTSIDE voxel takes the box's low corner to i32::MIN.
    if lo == OUTSIDE {
        let i = cells.iter().position(|c| *c == OUTSIDE).expect("a voxel outside");
        let p = cloud.positions[i];
        return Err(MapError::param(
            "ds_resolution",
            format!("point {i} at {p:?} is too far from the origin for voxels of {leaf} m"),
        ));
    }
    let (sy, sz) = ((hi[1] - lo[1] + 1) as u64, (hi[2] - lo[2] + 1) as u64);
    let keys: Vec<u64> = cells
        .par_iter()
        .map(|c| (((c[0] - lo[0]) as u64 * sy) + (c[1] - lo[1]) as u64) * sz + (c[2] - lo[2]) as u64)
        .collect();
    let (members, starts) = group_by_key(&keys);
    let groups: Vec<&[u32]> = starts.windows(2).map(|w| &members[w[0]..w[1]]).collect();

    let positions = groups
        .par_iter()
        .map(|g| {
            let mut s = [0.0f64; 3];
            for &m in *g {
                let p = cloud.positions[m as usize];
                for a in 0..3 {
                    s[a] += p[a] as f64;
                }
            }
            let k = g.len() as f64;
            [(s[0] / k) as f32, (s[1] / k) as f32, (s[2] / k) as f32]
        })
        .collect();
    let labels = cloud.labels.as_ref().map(|l| groups.par_iter().map(|g| majority_of(l, g)).collect());
    let fields = cloud
        .fields
        .iter()
        .map(|(name, v)| (name.clone(), groups.par_iter().map(|g| mean_of_valid(v, g)).collect()))
        .collect();
    Ok(PointCloud { positions, labels, fields })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centroid_majority_and_ties_to_the_smallest_label() {
        let cloud = PointCloud {
            positions: vec![
                [0.01, 0.01, 0.01],
                [0.03, 0.05, 0.07],
                [0.05, 0.02, 0.02],
                [0.15, 0.0, 0.0],
                [0.19, 0.0, 0.0],
            ],
            labels: Some(vec![3, 2, 2, 5, 4]),
            fields: BTreeMap::from([("friction".to_string(), vec![1.0, f32::NAN, 0.0, 1.0, 1.0])]),
        };
        let d = downsample(&cloud, 0.1).unwrap();
        assert_eq!(d.len(), 2);
        assert_eq!(d.labels.as_ref().unwrap(), &vec![2, 4]);
        let c = d.positions[0];
        assert!((c[0] - 0.03).abs() < 1e-6 && (c[1] - 0.026_666_667).abs() < 1e-6);
        assert_eq!(d.fields["friction"], vec![0.5, 1.0]);
    }

    #[test]
    fn negative_coordinates_floor_into_their_own_voxels() {
        let cloud = PointCloud { positions: vec![[-0.01, 0.0, 0.0], [0.01, 0.0, 0.0]], ..Default::default() };
        assert_eq!(downsample(&cloud, 0.1).unwrap().len(), 2);
    }

    #[test]
    fn non_positive_leaf_keeps_every_point() {
        let cloud = PointCloud { positions: vec![[0.0; 3], [0.0; 3]], ..Default::default() };
        assert_eq!(downsample(&cloud, -1.0).unwrap().len(), 2);
    }
}
