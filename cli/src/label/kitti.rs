//! Bird's-eye traversability on SemanticKITTI against a grid from the ground-truth labels.

#[allow(unused_imports)]
use super::*;

/// The bird's-eye traversability of labelled points: per cell `[traversable, other]` counts.
pub(super) fn bev_counts(
    geometry: &GridGeometry,
    points: &[[f32; 3]],
    labels: &[u32],
    set: &LabelSet,
    counts: &mut [[u32; 2]],
) {
    for (p, &l) in points.iter().zip(labels) {
        if l == 0 {
            continue;
        }
        if let Some(i) = geometry.index_of(p[0] as f64, p[1] as f64) {
            counts[i][usize::from(!set.is_traversable(l))] += 1;
        }
    }
}

/// Majority rule: 1 when most labelled points are traversable, 0 otherwise, 255 without points.
pub(super) fn majority(counts: &[[u32; 2]]) -> Vec<u8> {
    counts
        .iter()
        .map(|c| {
            if c[0] + c[1] == 0 {
                UNKNOWN
            } else if c[0] > c[1] {
                TRAVERSABLE
            } else {
                UNTRAVERSABLE
            }
        })
        .collect()
}

/// KITTI poses live in the first camera's frame (x right, y down, z forward);
/// the elevation map needs z up: `(x, y, z)_up = (z, −x, −y)_camera`.
pub(super) const KITTI_Z_UP: Transform =
    Transform::from_rows([[0.0, 0.0, 1.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0]]);

pub(super) fn run_kitti(cfg: &RawConfig, lc: &LabelingConfig, out: &Path) -> Result<Value> {
    let source = dataset::open(cfg)?;
    let n = source.len();
    if n == 0 {
        bail!("{} has no scans", source.describe());
    }
    let set = dataset::label_set(cfg)?.unwrap_or_else(LabelSet::semantickitti);
    let scans: Vec<mlmap_core::Scan> = (0..n).map(|i| source.scan(i)).collect::<Result<_, _>>()?;
    let center = {
        let s = scans.iter().map(|s| KITTI_Z_UP.apply(s.origin)).fold([0.0, 0.0], |a, o| [a[0] + o[0], a[1] + o[1]]);
        [s[0] / n as f64, s[1] / n as f64]
    };
    let mut map = new_map(lc, center)?;
    let map_points: Vec<Vec<[f32; 3]>> = scans
        .par_iter()
        .map(|s| s.points.iter().map(|&p| KITTI_Z_UP.compose(&s.to_map).apply_f32(p)).collect())
        .collect();
    for (s, p) in scans.iter().zip(&map_points) {
        map.integrate_points(p, KITTI_Z_UP.apply(s.origin));
    }
    let trav = compute_traversability(&map.elevation_layer(), &lc.traversability)?;
    let geometry = *trav.geometry();
    let predicted: Vec<u8> = binary_grid(&trav)
        .values()
        .iter()
        .map(|&v| {
            if v.is_nan() {
                UNKNOWN
            } else if v > 0.5 {
                TRAVERSABLE
            } else {
                UNTRAVERSABLE
            }
        })
        .collect();

    let mut gt_counts = vec![[0u32; 2]; geometry.len()];
    let mut net_counts = vec![[0u32; 2]; geometry.len()];
    let mut have_gt = true;
    for (i, (s, p)) in scans.iter().zip(&map_points).enumerate() {
        match source.ground_truth(i) {
            Ok(Some(gt)) => bev_counts(&geometry, p, &gt, &set, &mut gt_counts),
            Ok(None) | Err(_) => have_gt = false,
        }
        if let Some(l) = &s.labels {
            bev_counts(&geometry, p, l, &set, &mut net_counts);
        }
    }
    let mut written = Vec::new();
    write_grids(&trav, out, &mut written)?;
    let images = project_into_image_2(cfg, &scans, &geometry, &predicted, out, &mut written)?;
    let mut v = json!({
        "dataset": source.describe(),
        "protocol": "bird's-eye grid: geometric traversability vs majority of GT-labelled points per cell; \
                     cells unknown in either ignored",
        "scans": n,
        "resolution": geometry.resolution(),
        "known_cells": trav.elevation.known_count(),
        "images": images,
    });
    if have_gt {
        let gt = majority(&gt_counts);
        let mut iou = TraversabilityIou::new();
        iou.add_frame(&predicted, &gt)?;
        let mut net = TraversabilityIou::new();
        net.add_frame(&majority(&net_counts), &gt)?;
        let p = "gt_traversability.png".to_string();
        image_out::save_png(&image_out::traversability_image(&label_layer(&geometry, &gt)), out.join(&p))?;
        written.push(p);
        v["untraversable_iou"] = json!(iou.untraversable_iou());
        v["traversable_iou"] = json!(iou.traversable_iou());
        v["mean_iou"] = json!(iou.mean_iou());
        v["geometric"] = iou_json(&iou);
        v["network_bev"] = iou_json(&net);
        v["gt_cells"] = json!(gt.iter().filter(|&&g| g <= 1).count());
    }
    v["files"] = json!(written);
    Ok(v)
}

/// Label PNGs for `image_2/NNNNNN.png` when the sequence has them; returns a description.
fn project_into_image_2(
    cfg: &RawConfig,
    scans: &[mlmap_core::Scan],
    geometry: &GridGeometry,
    grid_labels: &[u8],
    out: &Path,
    written: &mut Vec<String>,
) -> Result<Value> {
    let Some(dir) = cfg.path("dir") else { return Ok(json!("none")) };
    let image_dir = dir.join("image_2");
    if !image_dir.is_dir() {
        return Ok(json!("none (the sequence folder has no image_2): no projection"));
    }
    let p2 = super::kitti_images::read_p2(&dir.join("calib.txt"))?;
    let kitti = mlmap_datasets::SemanticKitti::open(
        &dir,
        mlmap_datasets::SemanticKittiOptions {
            input_labels: None,
            ground_truth_labels: None,
            scan_num: Some(scans.len()),
            ..Default::default()
        },
    )?;
    let velodyne_to_camera = kitti.velodyne_to_camera();
    std::fs::create_dir_all(out.join("labels"))
        .with_context(|| format!("cannot create {}", out.join("labels").display()))?;
    let mut labelled = 0u64;
    let mut frames = 0usize;
    for (i, scan) in scans.iter().enumerate() {
        let path = image_dir.join(format!("{i:06}.png"));
        if !path.is_file() {
            continue;
        }
        let (w, h) = image::image_dimensions(&path).with_context(|| format!("cannot read {}", path.display()))?;
        let img =
            super::kitti_images::project_scan(scan, &velodyne_to_camera, &p2, &KITTI_Z_UP, geometry, grid_labels, w, h);
        labelled += img.pixels().filter(|p| p.0[0] != UNKNOWN).count() as u64;
        let name = format!("labels/{i:06}.png");
        mlmap_labeling::image_out::save_png(&img, out.join(&name))?;
        written.push(name);
        frames += 1;
    }
    Ok(json!({ "folder": "image_2", "frames": frames, "labelled_pixels": labelled,
               "rule": "LiDAR returns projected with Tr and P2; each pixel takes the grid call under its nearest return" }))
}
