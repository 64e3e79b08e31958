//! Labels for TartanAir folders (depth + poses): projection into the left camera.

#[allow(unused_imports)]
use super::*;

/// TartanAir's NED world (z down) → the z-up frame of the elevation map: `(x, −y, −z)`.
pub(super) const NED_TO_Z_UP: Transform =
    Transform::from_rows([[1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0]]);

/// TartanAir folder (`format: tartanair`, `dir`, optional `fx fy cx cy`): one global
/// elevation map from every frame's depth points, the TartanAir config, labels projected
/// into every frame; scored only when the folder has a traversability channel.
pub(super) fn run_tartanair(cfg: &RawConfig, lc: &LabelingConfig, options: &LabelOptions, out: &Path) -> Result<Value> {
    use mlmap_datasets::{TartanAir, TartanAirOptions};
    let dir = cfg.path("dir").ok_or_else(|| anyhow!("a TartanAir dataset needs `dir`"))?;
    // Labelling needs no semantic labels, only the traversability truth to score against.
    let ta_options = TartanAirOptions { semantic_folder: None, ..mlmap::dataset::tartanair_camera(cfg)? };
    let intrinsics = CameraIntrinsics { fx: ta_options.fx, fy: ta_options.fy, cx: ta_options.cx, cy: ta_options.cy };
    let ta = TartanAir::open(&dir, ta_options)?;
    let n = ta.len();
    if n == 0 {
        bail!("{} has no frames", ta.describe());
    }
    let frames: Vec<mlmap_datasets::RgbdFrame> = (0..n).map(|i| ta.frame(i)).collect::<Result<_, _>>()?;
    // The original layout's world is z-up already.
    let to_z_up = match ta.layout() {
        mlmap_datasets::TartanAirLayout::Raw => NED_TO_Z_UP,
        mlmap_datasets::TartanAirLayout::Original => Transform::IDENTITY,
    };
    let poses: Vec<Transform> = frames.iter().map(|f| to_z_up.compose(&f.camera_to_world)).collect();
    let center = {
        let s = poses.iter().fold([0.0, 0.0], |a, p| [a[0] + p.translation()[0], a[1] + p.translation()[1]]);
        [s[0] / n as f64, s[1] / n as f64]
    };
    let mut map = new_map(lc, center)?;
    for (i, pose) in poses.iter().enumerate() {
        let scan = ta.scan(i)?;
        let ceiling = options.ignore_above.map_or(f32::INFINITY, |h| (pose.translation()[2] + h) as f32);
        let points: Vec<[f32; 3]> =
            scan.points.iter().map(|&p| pose.apply_f32(p)).filter(|p| p[2] <= ceiling).collect();
        map.integrate_points(&points, pose.translation());
    }
    let trav = compute_traversability(&map.elevation_layer(), &lc.traversability)?;
    let mut written = Vec::new();
    write_grids(&trav, out, &mut written)?;
    let mut iou = TraversabilityIou::new();
    let mut scored = false;
    if options.frame_images {
        std::fs::create_dir_all(out.join("labels")).with_context(|| format!("cannot create {}", out.display()))?;
        std::fs::create_dir_all(out.join("overlay")).with_context(|| format!("cannot create {}", out.display()))?;
    }
    for (i, (f, pose)) in frames.iter().zip(&poses).enumerate() {
        let depth = DepthImage::new(f.width, f.height, &f.depth)?;
        let labels = project_traversability(&trav, &depth, &intrinsics, pose, &lc.projection)?;
        if let Some(t) = &f.traversability {
            let truth: Vec<u8> = t.iter().map(|&x| if x.is_nan() { UNKNOWN } else { u8::from(x >= 0.5) }).collect();
            iou.add_frame(&labels, &truth)?;
            scored = true;
        }
        if options.frame_images {
            let (w, h) = (f.width as u32, f.height as u32);
            let files = [format!("labels/{i:06}.png"), format!("overlay/{i:06}.png")];
            image_out::save_png(&image_out::label_image(w, h, &labels)?, out.join(&files[0]))?;
            let overlay = RgbImage::from_fn(w, h, |u, v| {
                let k = (v * w + u) as usize;
                let rgb = [f.rgb[3 * k], f.rgb[3 * k + 1], f.rgb[3 * k + 2]];
                let tint = match labels[k] {
                    TRAVERSABLE => [0u8, 255, 0],
                    UNTRAVERSABLE => [255, 0, 0],
                    _ => return Rgb(rgb),
                };
                Rgb([0, 1, 2].map(|c| ((rgb[c] as u16 + tint[c] as u16) / 2) as u8))
            });
            image_out::save_png(&overlay, out.join(&files[1]))?;
            written.extend(files);
        }
    }
    let mut v = json!({
        "dataset": ta.describe(),
        "protocol": if scored { "camera frames: projected labels vs the folder's traversability images" }
                    else { "no ground truth in the folder: labels only" },
        "frames": n,
        "known_cells": trav.elevation.known_count(),
    });
    if scored {
        v["untraversable_iou"] = json!(iou.untraversable_iou());
        v["traversable_iou"] = json!(iou.traversable_iou());
        v["mean_iou"] = json!(iou.mean_iou());
        v["geometric"] = iou_json(&iou);
    }
    v["files"] = json!(written);
    Ok(v)
}
