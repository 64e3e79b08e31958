//! Labels for the synthetic world: fused elevation maps per camera frame, projection, semantic filtering, scoring.

#[allow(unused_imports)]
use super::*;

/// A fused window: the traversability grid and, per cell, the network's votes
/// `[traversable, untraversable]` from the LiDAR points' predicted classes.
pub(super) struct Fused {
    trav: TraversabilityMap,
    votes: Vec<[u32; 2]>,
}

/// Fuses the given LiDAR frames (sensor-frame points) with the given poses.
pub(super) fn fuse(
    lc: &LabelingConfig,
    center: [f64; 2],
    frames: &[LidarFrame],
    poses: &[Transform],
    range: std::ops::RangeInclusive<usize>,
    set: &LabelSet,
    ignore_above: Option<f64>,
) -> Result<Fused> {
    let mut map = new_map(lc, center)?;
    let geometry = *map.geometry();
    let mut votes = vec![[0u32; 2]; geometry.len()];
    for k in range {
        let pose = &poses[k];
        let ceiling = ignore_above.map_or(f32::INFINITY, |h| (pose.translation()[2] + h) as f32);
        let points: Vec<[f32; 3]> = frames[k].scan.points.iter().map(|&p| pose.apply_f32(p)).collect();
        let kept: Vec<[f32; 3]> = points.iter().copied().filter(|p| p[2] <= ceiling).collect();
        map.integrate_points(&kept, pose.translation());
        if let Some(labels) = &frames[k].scan.labels {
            for (p, &l) in points.iter().zip(labels) {
                if p[2] > ceiling {
                    continue;
                }
                let slot = if set.traversable.contains(&l) {
                    0
                } else if set.untraversable.contains(&l) {
                    1
                } else {
                    continue;
                };
                if let Some(i) = geometry.index_of(p[0] as f64, p[1] as f64) {
                    votes[i][slot] += 1;
                }
            }
        }
    }
    Ok(Fused { trav: compute_traversability(&map.elevation_layer(), &lc.traversability)?, votes })
}

/// How the geometric labels are filtered with the network's semantics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SemanticFilter {
    /// No filtering: the geometric labels.
    None,
    /// The paper's rule: AND with the camera frame's own predicted classes, per pixel.
    Pixel,
    /// AND per map cell with the majority vote of the predicted classes of all
    /// LiDAR points that fell into the cell in the fused window.
    Cells,
}

impl SemanticFilter {
    pub const ALL: [SemanticFilter; 3] = [SemanticFilter::None, SemanticFilter::Pixel, SemanticFilter::Cells];

    pub fn key(self) -> &'static str {
        match self {
            SemanticFilter::None => "geometric",
            SemanticFilter::Pixel => "pixel_semantic",
            SemanticFilter::Cells => "cell_semantic",
        }
    }

    pub fn describe(self) -> &'static str {
        match self {
            SemanticFilter::None => "geometric",
            SemanticFilter::Pixel => "+ pixel semantic AND (paper)",
            SemanticFilter::Cells => "+ cell semantic vote AND",
        }
    }

    pub(super) fn parse(s: &str) -> Option<SemanticFilter> {
        Some(match s {
            "none" | "geometric" => SemanticFilter::None,
            "pixel" => SemanticFilter::Pixel,
            "cells" => SemanticFilter::Cells,
            _ => return None,
        })
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// Labels of one camera frame, one image per [`SemanticFilter`].
pub(super) fn label_frame(
    lc: &LabelingConfig,
    fused: &Fused,
    camera: &CameraFrame,
    camera_pose: &Transform,
    set: &LabelSet,
    ceiling: Option<f64>,
) -> Result<[Vec<u8>; 3]> {
    let depth = DepthImage::new(camera.rgbd.width, camera.rgbd.height, &camera.rgbd.depth)?;
    let intrinsics =
        CameraIntrinsics { fx: camera.rgbd.fx, fy: camera.rgbd.fy, cx: camera.rgbd.cx, cy: camera.rgbd.cy };
    let mut geometric = project_traversability(&fused.trav, &depth, &intrinsics, camera_pose, &lc.projection)?;
    if let Some(ceiling) = ceiling {
        above_ceiling_untraversable(&mut geometric, camera, camera_pose, ceiling);
    }
    let classes: Vec<u32> = camera.pred_class.iter().map(|&c| c as u32).collect();
    let semantic = semantic_traversability(&classes, &set.traversable, &set.untraversable);
    let pixel = and_with_semantic_traversability(&geometric, &semantic)?;
    // The cell vote as a one-cell-per-pixel semantic image, through the same projection.
    let mut voted_map = fused.trav.clone();
    for (score, v) in voted_map.traversability.values_mut().iter_mut().zip(&fused.votes) {
        if !score.is_nan() {
            *score = if v[0] + v[1] == 0 {
                f32::NAN
            } else if v[0] > v[1] {
                1.0
            } else {
                0.0
            };
        }
    }
    voted_map.threshold = 0.5;
    let cell_semantic = project_traversability(&voted_map, &depth, &intrinsics, camera_pose, &lc.projection)?;
    let cells = and_with_semantic_traversability(&geometric, &cell_semantic)?;
    Ok([geometric, pixel, cells])
}

/// Pixels whose back-projected point lies above `ceiling` (map z) are
/// untraversable: they see a surface above the robot's clearance (a canopy, the
/// upper part of a wall), not ground it could drive on; the map, cropped at the
/// same height, holds nothing there and its cell below would say "traversable".
pub(super) fn above_ceiling_untraversable(
    labels: &mut [u8],
    camera: &CameraFrame,
    camera_pose: &Transform,
    ceiling: f64,
) {
    for (i, label) in labels.iter_mut().enumerate() {
        let d = camera.rgbd.depth[i] as f64;
        if !d.is_finite() || d <= 0.0 {
            continue;
        }
        let (u, v) = ((i % camera.rgbd.width) as f64, (i / camera.rgbd.width) as f64);
        let p = camera_pose.apply([
            (u - camera.rgbd.cx) / camera.rgbd.fx * d,
            (v - camera.rgbd.cy) / camera.rgbd.fy * d,
            d,
        ]);
        if p[2] > ceiling {
            *label = UNTRAVERSABLE;
        }
    }
}

pub(super) struct PoseRun {
    iou: [TraversabilityIou; 3],
    per_frame: Vec<[TraversabilityIou; 3]>,
    labels: Vec<[Vec<u8>; 3]>,
}

#[allow(clippy::too_many_arguments)]
pub(super) fn label_all(
    lc: &LabelingConfig,
    options: &LabelOptions,
    lidar: &[LidarFrame],
    cameras: &[CameraFrame],
    poses: &[Transform],
    mount: &Transform,
    set: &LabelSet,
    global_center: [f64; 2],
) -> Result<PoseRun> {
    let n = lidar.len();
    let global = match options.window {
        None => Some(fuse(lc, global_center, lidar, poses, 0..=n - 1, set, options.ignore_above)?),
        Some(_) => None,
    };
    let labels: Vec<[Vec<u8>; 3]> = (0..n)
        .into_par_iter()
        .map(|t| {
            let camera_pose = poses[t].compose(mount);
            let local;
            let fused = match (&global, options.window) {
                (Some(g), _) => g,
                (None, Some(l)) => {
                    let c = poses[t].translation();
                    let range = t.saturating_sub(options.before)..=(t + l).min(n - 1);
                    local = fuse(lc, [c[0], c[1]], lidar, poses, range, set, options.ignore_above)?;
                    &local
                }
                (None, None) => unreachable!("a global map exists when there is no window"),
            };
            let ceiling = options.ignore_above.map(|h| poses[t].translation()[2] + h);
            label_frame(lc, fused, &cameras[t], &camera_pose, set, ceiling)
        })
        .collect::<Result<_>>()?;
    let mut run = PoseRun { iou: [TraversabilityIou::new(); 3], per_frame: Vec::new(), labels: Vec::new() };
    for (l, camera) in labels.iter().zip(cameras) {
        let mut frame = [TraversabilityIou::new(); 3];
        for k in 0..3 {
            frame[k].add_frame(&l[k], &camera.truth_traversable)?;
            run.iou[k].merge(&frame[k]);
        }
        run.per_frame.push(frame);
    }
    run.labels = labels;
    Ok(run)
}

pub(super) fn run_synthetic(cfg: &RawConfig, lc: &LabelingConfig, options: &LabelOptions, out: &Path) -> Result<Value> {
    let world = dataset::synthetic_world(cfg)?;
    let n = world.len();
    if n == 0 {
        bail!("the synthetic world has no frames");
    }
    let set = mlmap_sim::label_set();
    let lidar: Vec<LidarFrame> = (0..n).into_par_iter().map(|i| world.lidar(i)).collect();
    let cameras: Vec<CameraFrame> = (0..n).into_par_iter().map(|i| world.camera(i)).collect();
    let exact: Vec<Transform> = (0..n).map(|i| world.pose(i)).collect();
    let mount = exact[0].inverse().compose(&world.camera_pose(0));
    let estimated = estimated_poses(&exact, &options.drift);
    let (lo, hi) = world.extent();
    let center = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];

    let exact_run = label_all(lc, options, &lidar, &cameras, &exact, &mount, &set, center)?;
    let estimated_run = label_all(lc, options, &lidar, &cameras, &estimated, &mount, &set, center)?;
    let h = options.filter.index();

    // Where the headline labels (exact poses) go wrong, by true class.
    let by_class = errors_by_class(&cameras, &exact_run, h);

    // The network alone (its own traversability head), for reference.
    let mut network = TraversabilityIou::new();
    for c in &cameras {
        network.add_frame(&c.pred_traversable, &c.truth_traversable)?;
    }

    // Pictures: per frame (exact poses) and the global grids.
    let mut written = Vec::new();
    if options.frame_images {
        for dir in ["labels", "labels_geometric", "labels_estimated", "overlay", "errors"] {
            std::fs::create_dir_all(out.join(dir)).with_context(|| format!("cannot create {}", out.display()))?;
        }
        let images: Vec<Result<Vec<String>>> = (0..n)
            .into_par_iter()
            .map(|t| {
                let c = &cameras[t];
                let (w, h_px) = (c.rgbd.width as u32, c.rgbd.height as u32);
                let main = &exact_run.labels[t][h];
                let files = [
                    format!("labels/{t:06}.png"),
                    format!("labels_geometric/{t:06}.png"),
                    format!("labels_estimated/{t:06}.png"),
                    format!("overlay/{t:06}.png"),
                    format!("errors/{t:06}.png"),
                ];
                image_out::save_png(&image_out::label_image(w, h_px, main)?, out.join(&files[0]))?;
                image_out::save_png(&image_out::label_image(w, h_px, &exact_run.labels[t][0])?, out.join(&files[1]))?;
                image_out::save_png(
                    &image_out::label_image(w, h_px, &estimated_run.labels[t][h])?,
                    out.join(&files[2]),
                )?;
                image_out::save_png(&overlay(c, main), out.join(&files[3]))?;
                image_out::save_png(&error_image(c, main), out.join(&files[4]))?;
                Ok(files.to_vec())
            })
            .collect();
        for f in images {
            written.extend(f?);
        }
    }
    let global = fuse(lc, center, &lidar, &exact, 0..=n - 1, &set, options.ignore_above)?;
    write_grids(&global.trav, out, &mut written)?;
    let global_est = fuse(lc, center, &lidar, &estimated, 0..=n - 1, &set, options.ignore_above)?;
    let p = "traversability_estimated.png".to_string();
    image_out::save_png(&image_out::traversability_image(&global_est.trav.traversability), out.join(&p))?;
    written.push(p);

    let drift_end = distance(&exact[n - 1], &estimated[n - 1]);
    let path_length: f64 = exact.windows(2).map(|w| distance(&w[0], &w[1])).sum();
    let head = exact_run.iou[h];
    let runs = |r: &PoseRun| -> Value {
        let m: serde_json::Map<String, Value> =
            SemanticFilter::ALL.iter().map(|f| (f.key().to_string(), iou_json(&r.iou[f.index()]))).collect();
        Value::Object(m)
    };
    let per_frame: Vec<Value> = exact_run
        .per_frame
        .iter()
        .zip(&estimated_run.per_frame)
        .enumerate()
        .map(|(t, (e, s))| {
            let m = |r: &[TraversabilityIou; 3]| -> Value {
                let o: serde_json::Map<String, Value> =
                    SemanticFilter::ALL.iter().map(|f| (f.key().to_string(), json!(r[f.index()].mean_iou()))).collect();
                Value::Object(o)
            };
            json!({"frame": t, "exact": m(e), "estimated": m(s)})
        })
        .collect();
    Ok(json!({
        "dataset": format!("synthetic world, {n} frames"),
        "protocol": "camera frames: generated labels vs exact truth_traversable, pixels known in both, pooled",
        "headline": format!("exact poses, {}", options.filter.describe()),
        "untraversable_iou": head.untraversable_iou(),
        "traversable_iou": head.traversable_iou(),
        "mean_iou": head.mean_iou(),
        "labelled_share": labelled_share(&cameras, &exact_run, h),
        "map": match options.window {
            Some(l) if options.before == 0 => format!("frames t..t+{l}"),
            Some(l) => format!("frames t-{}..t+{l}", options.before),
            None => "global (all frames)".to_string(),
        },
        "ignore_above_m": options.ignore_above,
        "exact": runs(&exact_run),
        "estimated": runs(&estimated_run),
        "network_only": iou_json(&network),
        "drift": {
            "seed": options.drift.seed,
            "translation_per_m": options.drift.translation_per_m,
            "yaw_per_m": options.drift.yaw_per_m,
            "tilt_per_m": options.drift.tilt_per_m,
            "path_length_m": path_length,
            "final_position_error_m": drift_end,
            "max_position_error_m": exact.iter().zip(&estimated).map(|(a, b)| distance(a, b)).fold(0.0, f64::max),
        },
        "errors_by_class": by_class,
        "per_frame_mean_iou": per_frame,
        "files": written,
    }))
}

/// Share of the pixels with known truth that got a label (0 or 1).
pub(super) fn labelled_share(cameras: &[CameraFrame], run: &PoseRun, k: usize) -> f64 {
    let (mut known, mut labelled) = (0u64, 0u64);
    for (c, l) in cameras.iter().zip(&run.labels) {
        for (&t, &p) in c.truth_traversable.iter().zip(&l[k]) {
            if t <= 1 {
                known += 1;
                labelled += u64::from(p <= 1);
            }
        }
    }
    if known == 0 {
        0.0
    } else {
        labelled as f64 / known as f64
    }
}

/// Per true class: pixels with known truth, labelled traversable / untraversable / unknown,
/// and how many of them are truly traversable.
pub(super) fn errors_by_class(cameras: &[CameraFrame], run: &PoseRun, k: usize) -> Value {
    let set = mlmap_sim::label_set();
    let mut counts = std::collections::BTreeMap::<u8, [u64; 5]>::new();
    for (c, l) in cameras.iter().zip(&run.labels) {
        let labels = &l[k];
        for ((&class, &truth), &label) in c.truth_class.iter().zip(&c.truth_traversable).zip(labels) {
            if truth > 1 {
                continue;
            }
            let e = counts.entry(class).or_default();
            e[0] += 1;
            match label {
                TRAVERSABLE => e[1] += 1,
                UNTRAVERSABLE => e[2] += 1,
                _ => e[3] += 1,
            }
            if truth == 1 {
                e[4] += 1;
            }
        }
    }
    let mut wrong = std::collections::BTreeMap::<u8, [u64; 2]>::new();
    for (c, l) in cameras.iter().zip(&run.labels) {
        let labels = &l[k];
        for ((&class, &truth), &label) in c.truth_class.iter().zip(&c.truth_traversable).zip(labels) {
            let w = wrong.entry(class).or_default();
            match (truth, label) {
                (0, TRAVERSABLE) => w[0] += 1,
                (1, UNTRAVERSABLE) => w[1] += 1,
                _ => {}
            }
        }
    }
    Value::Array(
        counts
            .iter()
            .map(|(&class, e)| {
                let w = wrong.get(&class).copied().unwrap_or_default();
                json!({
                    "class": class,
                    "name": set.name(class as u32).unwrap_or("?"),
                    "pixels": e[0],
                    "truly_traversable": e[4],
                    "labelled_traversable": e[1],
                    "labelled_untraversable": e[2],
                    "unknown": e[3],
                    "false_traversable": w[0],
                    "false_untraversable": w[1],
                })
            })
            .collect(),
    )
}
