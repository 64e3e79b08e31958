//! Projection of the KITTI traversability grid into `image_2` (the left colour
//! camera), where a sequence has images: every LiDAR return is carried into the
//! camera with `Tr` (velodyne → camera 0) and the `P2` projection of `calib.txt`,
//! and its pixel takes the label of the grid cell under the return (1
//! traversable, 0 untraversable, 255 unknown or no return). KITTI has no dense
//! depth, so the labels are as sparse as the LiDAR's image footprint.

use std::path::Path;

use anyhow::{anyhow, bail, Context, Result};
use image::{GrayImage, Luma};
use mlmap_core::{Scan, Transform};
use mlmap_labeling::{GridGeometry, TRAVERSABLE, UNKNOWN, UNTRAVERSABLE};

/// The 3×4 `P2` projection matrix of a KITTI `calib.txt`.
pub(super) fn read_p2(calib: &Path) -> Result<[[f64; 4]; 3]> {
    let text = std::fs::read_to_string(calib).with_context(|| format!("cannot read {}", calib.display()))?;
    let line =
        text.lines().find(|l| l.starts_with("P2:")).ok_or_else(|| anyhow!("{}: no `P2:` line", calib.display()))?;
    let v: Vec<f64> = line[3..]
        .split_whitespace()
        .map(|t| t.parse::<f64>().map_err(|_| anyhow!("{}: `P2:` has a non-number `{t}`", calib.display())))
        .collect::<Result<_>>()?;
    if v.len() != 12 {
        bail!("{}: `P2:` has {} values, expected 12", calib.display(), v.len());
    }
    Ok([[v[0], v[1], v[2], v[3]], [v[4], v[5], v[6], v[7]], [v[8], v[9], v[10], v[11]]])
}

/// Sparse labels of one image: the grid's call at each return that falls inside it.
#[allow(clippy::too_many_arguments)]
pub(super) fn project_scan(
    scan: &Scan,
    velodyne_to_camera: &Transform,
    p2: &[[f64; 4]; 3],
    to_grid: &Transform,
    geometry: &GridGeometry,
    grid_labels: &[u8],
    width: u32,
    height: u32,
) -> GrayImage {
    let mut img = GrayImage::from_pixel(width, height, Luma([UNKNOWN]));
    let mut depth = vec![f64::INFINITY; (width * height) as usize];
    let to_grid = to_grid.compose(&scan.to_map);
    for &p in &scan.points {
        let c = velodyne_to_camera.apply([p[0] as f64, p[1] as f64, p[2] as f64]);
        let w = p2[2][0] * c[0] + p2[2][1] * c[1] + p2[2][2] * c[2] + p2[2][3];
        if w <= 0.1 {
            continue;
        }
        let u = (p2[0][0] * c[0] + p2[0][1] * c[1] + p2[0][2] * c[2] + p2[0][3]) / w;
        let v = (p2[1][0] * c[0] + p2[1][1] * c[1] + p2[1][2] * c[2] + p2[1][3]) / w;
        if !(u >= 0.0 && v >= 0.0 && u < width as f64 && v < height as f64) {
            continue;
        }
        let (u, v) = (u as u32, v as u32);
        let k = (v * width + u) as usize;
        // The nearest return owns the pixel.
        if w >= depth[k] {
            continue;
        }
        depth[k] = w;
        let g = to_grid.apply_f32(p);
        let label = geometry.index_of(g[0] as f64, g[1] as f64).map_or(UNKNOWN, |i| grid_labels[i]);
        let label = if label == TRAVERSABLE || label == UNTRAVERSABLE { label } else { UNKNOWN };
        img.put_pixel(u, v, Luma([label]));
    }
    img
}
