//! `mlmap demo`: the whole pipeline on the built-in synthetic world, no data
//! files and no ROS: generate the world, map semantics + traversability
//! (network only) + semantic-traversability + friction, evaluate against the
//! world's exact ground truth, write the map, the metrics and pictures.
//!
//! **Input.** By default the map is fed the LiDAR sweeps labelled by the
//! world's *simulated* network (class confusions, boundary and range errors at
//! a chosen accuracy). With `model` (`mlmap demo --model net.onnx`, or
//! `--set model=...`) it is fed the camera frames instead, labelled by the
//! trained ONNX network: each RGB frame is segmented
//! ([`mlmap_frontend::Segmenter`]) and back-projected with its depth,
//! intrinsics and pose ([`mlmap_frontend::backproject`], every `stride`-th
//! pixel), exactly what `mlmap run` does on the written frames with
//! `model:`. The evaluation is unchanged: the reprojection table scores the
//! network's per-pixel calls (the "single-frame segmentation" row) and the map
//! layers on the same pixels, the voxel table uses the network's last call
//! per cell, the semantic mIoU compares per-point classes with the exact
//! truth. The camera carries no friction sensor, so the friction layer stays
//! at its prior in that mode.

use std::collections::HashMap;
use std::path::Path;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use mlmap_core::{CellIndex, CellState, Map, Scan};
use mlmap_frontend::{backproject, Intrinsics, Segmenter};
use mlmap_sim::{CameraFrame, SurfaceTruth, SyntheticWorld, NUM_CLASSES};
use rayon::prelude::*;
use serde_json::{json, Value};

use crate::eval::{self, CellTruth};
use crate::progress;
use mlmap::config::RawConfig;
use mlmap::{dataset, setup};
use mlmap_io::figure::{figure, Legend};
use mlmap_io::render::{self, TopDown};

/// The embedded default: the paper's multilayer method on the synthetic world.
pub const METHOD: &str = include_str!("../../config/methods/multilayer.yaml");
pub const DATASET: &str = include_str!("../../config/datasets/synthetic.yaml");

/// Map layers of the table, in its order.
pub const TRAVERSABILITY_LAYERS: [&str; 2] = ["traversability", "semantic_traversability"];

pub fn default_config(sets: &[String]) -> Result<RawConfig> {
    let mut c = RawConfig::default();
    c.load_str(METHOD, "config/methods/multilayer.yaml (built in)")?;
    c.load_str(DATASET, "config/datasets/synthetic.yaml (built in)")?;
    for s in sets {
        c.set(s)?;
    }
    Ok(c)
}

/// Everything the demo computes.
pub struct DemoOutcome {
    pub metrics: Value,
    pub map: Map,
}

fn row_json(r: &eval::IouRow) -> Value {
    json!({ "untraversable_iou": r.untraversable_iou, "traversable_iou": r.traversable_iou, "mean_iou": r.mean_iou })
}

/// Mean absolute error of the friction layer against the true friction, and of the prior.
fn friction_error(map: &Map, truth: &HashMap<CellIndex, CellTruth>) -> Value {
    let Some((l, g)) = map.layer("friction") else { return Value::Null };
    let mu0 = l.params()["mu0"].as_f64().unwrap_or(0.0);
    let (mut err, mut prior_err, mut n) = (0.0f64, 0.0f64, 0u64);
    let mut keys: Vec<&CellIndex> = truth.keys().collect();
    keys.sort_unstable();
    for c in keys {
        let t = truth[c];
        if t.field_n == 0 {
            continue;
        }
        let (b, i) = map.geometry().locate(*c);
        let v = l.value(g.cell(b.key(), i).as_deref());
        if let (CellState::Observed, Some(m)) = (v.state, v.p) {
            let gt = t.field_sum / t.field_n as f64;
            err += (m as f64 - gt).abs();
            prior_err += (mu0 - gt).abs();
            n += 1;
        }
    }
    let d = n.max(1) as f64;
    json!({ "mean_abs_error": err / d, "prior_mean_abs_error": prior_err / d, "cells": n })
}

fn write_images(out: &Path, map: &Map, samples: &[([f32; 3], SurfaceTruth)], view: &TopDown) -> Result<Vec<String>> {
    let set = mlmap_sim::label_set();
    let class_colour = |c: u32| set.color(c).unwrap_or([255, 255, 255]);
    let classes = Legend::Classes(set.classes.iter().skip(1).map(|c| (c.name.clone(), c.color)).collect());
    let scale =
        |title: &str, hi: f64, colour: fn(f64) -> [u8; 3]| Legend::Scale { title: title.into(), lo: 0.0, hi, colour };
    let traversable = scale("P(traversable)", 1.0, render::red_green);
    // Variance on the paper's [0, 0.25] jet scale.
    let variance = scale("variance", 0.25, render::jet);
    let friction = scale("friction", 1.0, render::jet);
    let mut written = Vec::new();
    let mut save = |name: &str, img: Option<image::RgbImage>, legend: &Legend| -> Result<()> {
        if let Some(img) = img {
            render::save(&figure(&img, view.res, legend), &out.join(name))?;
            written.push(name.to_string());
        }
        Ok(())
    };
    let occupied_class =
        |v: &mlmap_core::CellValue| (v.state == CellState::Occupied).then(|| class_colour(v.class.unwrap_or(0)));
    save("semantic.png", view.layer(map, "semantic", occupied_class), &classes)?;
    for layer in TRAVERSABILITY_LAYERS {
        save(
            &format!("{layer}.png"),
            view.layer(map, layer, |v| v.p.map(|p| render::red_green(p as f64))),
            &traversable,
        )?;
        let img = view.layer(map, layer, |v| v.variance.map(|x| render::jet(x as f64 / 0.25)));
        save(&format!("{layer}_variance.png"), img, &variance)?;
    }
    let img = view.layer(map, "semantic", |v| v.variance.map(|x| render::jet(x as f64 / 0.25)));
    save("semantic_variance.png", img, &variance)?;
    save("friction.png", view.layer(map, "friction", |v| v.p.map(|f| render::jet(f as f64))), &friction)?;
    let pos = |p: &[f32; 3]| [p[0] as f64, p[1] as f64, p[2] as f64];
    let img = view.draw(samples.iter().map(|(p, t)| (pos(p), class_colour(t.class))));
    save("truth_semantic.png", Some(img), &classes)?;
    let truth = |t: bool| render::red_green(if t { 1.0 } else { 0.0 });
    let img = view.draw(samples.iter().map(|(p, t)| (pos(p), truth(t.traversable))));
    let two = Legend::Classes(vec![("traversable".into(), truth(true)), ("untraversable".into(), truth(false))]);
    save("truth_traversability.png", Some(img), &two)?;
    let known = samples.iter().filter(|(_, t)| t.friction.is_finite());
    save(
        "truth_friction.png",
        Some(view.draw(known.map(|(p, t)| (pos(p), render::jet(t.friction as f64))))),
        &friction,
    )?;
    Ok(written)
}

/// The camera frames as a segmentation training set, in the layout of
/// `training/`'s `FolderDataset`: `rgb/`, `semantic/` (class ids, 255 where no
/// surface) and `traversability/` (1 / 0, 255 where no surface) PNGs; and as a
/// complete RGB-D dataset (`format: rgbd`, `mlmap_datasets::rgbd`): depth
/// (`depth/NNNNNN.npy`, float32 metres, 0 where no surface), `poses.txt`
/// (optical frame → world, row-major 3×4) and `dataset.yaml` with the
/// intrinsics, which `mlmap run --dataset DIR/frames/dataset.yaml` reads.
fn write_training_frames(dir: &Path, cameras: &[CameraFrame]) -> Result<usize> {
    for sub in ["rgb", "semantic", "traversability", "depth"] {
        std::fs::create_dir_all(dir.join(sub)).with_context(|| format!("cannot create {}", dir.join(sub).display()))?;
    }
    cameras.par_iter().enumerate().try_for_each(|(i, c)| -> Result<()> {
        let (w, h) = (c.rgbd.width as u32, c.rgbd.height as u32);
        let name = format!("{i:06}.png");
        let rgb = image::RgbImage::from_raw(w, h, c.rgbd.rgb.clone()).context("camera frame size")?;
        let semantic: Vec<u8> = c.truth_class.iter().map(|&k| if k == 0 { 255 } else { k }).collect();
        let gray = |v: Vec<u8>| image::GrayImage::from_raw(w, h, v).context("camera frame size");
        render::save_any(&rgb, &dir.join("rgb").join(&name))?;
        render::save_any(&gray(semantic)?, &dir.join("semantic").join(&name))?;
        render::save_any(&gray(c.truth_traversable.clone())?, &dir.join("traversability").join(&name))?;
        mlmap_datasets::rgbd::write_depth(
            &dir.join("depth").join(format!("{i:06}.npy")),
            c.rgbd.width,
            c.rgbd.height,
            &c.rgbd.depth,
        )?;
        Ok(())
    })?;
    let poses: Vec<_> = cameras.iter().map(|c| c.rgbd.camera_to_world).collect();
    mlmap_datasets::rgbd::write_poses(&dir.join(mlmap_datasets::rgbd::POSES_FILE), &poses)?;
    if let Some(c) = cameras.first() {
        let yaml = format!(
            "# Written by `mlmap demo`: its camera frames as an RGB-D dataset (datasets/src/rgbd.rs).\n\
             # mlmap run --method config/methods/multilayer.yaml --dataset THIS_FILE [--set model=models/mtl_tiny.onnx]\n\
             # Without `model` the label folders (the exact truth) are the input labels; with it the\n\
             # network labels every frame and the folders are the ground truth.\n\
             format: rgbd\ndir: .\nfx: {:?}\nfy: {:?}\ncx: {:?}\ncy: {:?}\n\
             label_set: synthetic\nnum_class: {NUM_CLASSES}\n\
             semantic_img_folder: semantic\ntraversability_img_folder: traversability\n",
            c.rgbd.fx, c.rgbd.fy, c.rgbd.cx, c.rgbd.cy
        );
        let path = dir.join("dataset.yaml");
        mlmap_core::atomic::write_bytes_atomic(&path, yaml.as_bytes())?;
    }
    Ok(cameras.len())
}

/// What the map is fed: scans, the exact class of every point, and how they were made.
struct MappedInput {
    scans: Vec<Scan>,
    truth: Vec<Vec<u32>>,
    describe: String,
    network_seconds: f64,
}

/// The LiDAR sweeps with the simulated network's labels.
fn lidar_input(world: &SyntheticWorld) -> MappedInput {
    let frames: Vec<_> = (0..world.len()).into_par_iter().map(|i| world.lidar(i)).collect();
    let truth = frames.iter().map(|f| f.truth.iter().map(|t| t.class).collect()).collect();
    MappedInput {
        scans: frames.into_iter().map(|f| f.scan).collect(),
        truth,
        describe: "LiDAR sweeps labelled by the simulated network".into(),
        network_seconds: 0.0,
    }
}

/// The camera frames labelled by the ONNX network; the network's per-pixel calls
/// replace the simulated network's in `cameras` (for the reprojection table).
fn network_input(cameras: &mut [CameraFrame], model: &Path, threads: usize, stride: usize) -> Result<MappedInput> {
    let mut segmenter = Segmenter::load(model, threads).context("cannot load the segmentation network")?;
    let bar = progress::bar(cameras.len() as u64, "segmenting the camera frames");
    let t = Instant::now();
    let (mut scans, mut truth) = (Vec::new(), Vec::new());
    for (i, c) in cameras.iter_mut().enumerate() {
        let seg =
            segmenter.segment(&c.rgbd.rgb, c.rgbd.width, c.rgbd.height).with_context(|| format!("camera frame {i}"))?;
        if seg.num_classes > NUM_CLASSES as usize {
            bail!(
                "the model {} has {} semantic classes, the synthetic world {NUM_CLASSES}",
                model.display(),
                seg.num_classes
            );
        }
        let intrinsics = Intrinsics { fx: c.rgbd.fx, fy: c.rgbd.fy, cx: c.rgbd.cx, cy: c.rgbd.cy };
        let scan = backproject(&seg, &c.rgbd.depth, intrinsics, c.rgbd.camera_to_world, stride)
            .with_context(|| format!("camera frame {i}"))?;
        let mut classes = Vec::with_capacity(scan.len());
        for v in (0..c.rgbd.height).step_by(stride) {
            for u in (0..c.rgbd.width).step_by(stride) {
                if c.rgbd.depth[v * c.rgbd.width + u] > 0.0 {
                    classes.push(c.truth_class[v * c.rgbd.width + u] as u32);
                }
            }
        }
        debug_assert_eq!(classes.len(), scan.len());
        for p in 0..c.rgbd.width * c.rgbd.height {
            if c.rgbd.depth[p] > 0.0 {
                c.pred_class[p] = seg.classes[p];
                c.pred_traversable[p] = u8::from(seg.traversable_probability[p] > 0.5);
            }
        }
        scans.push(scan);
        truth.push(classes);
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(MappedInput {
        scans,
        truth,
        describe: format!("camera frames labelled by the network {}", model.display()),
        network_seconds: t.elapsed().as_secs_f64(),
    })
}

/// Runs the demo with the built-in configuration (plus `sets`), writing into `out`.
pub fn run(out: &Path, sets: &[String]) -> Result<DemoOutcome> {
    let started = Instant::now();
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let cfg = default_config(sets)?;
    let world = dataset::synthetic_world(&cfg)?;
    let mut map = setup::new_map(&cfg)?;
    let mut cameras: Vec<CameraFrame> = (0..world.len()).into_par_iter().map(|i| world.camera(i)).collect();
    let input = match cfg.path("model") {
        None => lidar_input(&world),
        Some(model) => {
            let threads = cfg.i64_or("model_threads", 0).max(0) as usize;
            let stride = cfg.i64_or("stride", 1);
            if stride < 1 {
                bail!("parameter `stride` must be at least 1, got {stride}");
            }
            network_input(&mut cameras, &model, threads, stride as usize)?
        }
    };

    let bar = progress::bar(input.scans.len() as u64, "mapping the synthetic world");
    let t_map = Instant::now();
    for (i, scan) in input.scans.iter().enumerate() {
        map.insert(scan).with_context(|| format!("synthetic scan {i}"))?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    let mapping_seconds = t_map.elapsed().as_secs_f64();

    let frames: Vec<_> = cameras.iter().map(CameraFrame::truth_frame).collect();
    let reprojection = eval::eval_reprojection(&map, &TRAVERSABILITY_LAYERS, &frames)?;
    // Dense enough that every cell and every pixel gets samples.
    let samples = world.surface_samples(map.geometry().resolution() / 2.0);
    let truth_samples: Vec<_> = samples.iter().map(|(p, t)| t.sample_at(*p)).collect();
    let truth = eval::cell_truth(&truth_samples, &map);
    let voxel = eval::eval_voxels(&map, &TRAVERSABILITY_LAYERS, &truth, &eval::last_network_call(&input.scans, &map))?;
    let semantic = eval::eval_points_with(&map, "semantic", input.scans.len(), &Default::default(), |i| {
        Ok((input.scans[i].clone(), input.truth[i].clone()))
    })?;
    let variance = eval::mean_variance(&map, &TRAVERSABILITY_LAYERS)?;

    let map_path = out.join("map.mlmap");
    setup::save_map(&map, &map_path)?;
    let (min, max) = world.extent();
    let view = TopDown::new(min, max, map.geometry().resolution());
    let images = write_images(out, &map, &samples, &view)?;
    let training_frames = write_training_frames(&out.join("frames"), &cameras)?;

    let mut metrics = json!({
        "segmentation": row_json(&reprojection.segmentation),
        "traversability_mapping": row_json(&reprojection.layers[0].1),
        "semantic_traversability_mapping": row_json(&reprojection.layers[1].1),
        "pixels": reprojection.samples,
        "voxel": {
            "segmentation": row_json(&voxel.segmentation),
            "traversability_mapping": row_json(&voxel.layers[0].1),
            "semantic_traversability_mapping": row_json(&voxel.layers[1].1),
            "cells": voxel.cells,
        },
        "semantic_miou": { "segmentation": semantic.input.miou, "mapping": semantic.final_map.as_ref().map(|m| m.miou) },
        "traversability_variance": {
            "traversability_mapping": variance[0],
            "semantic_traversability_mapping": variance[1],
        },
        "friction": friction_error(&map, &truth),
        "map": crate::summary::summarize(&map, Some(&map_path)),
        "images": images,
        "training_frames": training_frames,
        "scans": world.len(),
        "input": input.describe,
        "network_seconds": input.network_seconds,
        "mapping_seconds": mapping_seconds,
        "config": cfg.to_json(),
    });
    metrics["seconds"] = json!(started.elapsed().as_secs_f64());
    let path = out.join("metrics.json");
    mlmap_core::atomic::write_bytes_atomic(&path, serde_json::to_string_pretty(&metrics)?.as_bytes())?;
    Ok(DemoOutcome { metrics, map })
}

/// The metrics as the paper's table.
pub fn table(m: &Value) -> String {
    let row = |name: &str, r: &Value| {
        format!(
            "{name:<34} {:>8.2} {:>8.2} {:>8.2}\n",
            r["untraversable_iou"].as_f64().unwrap_or(0.0),
            r["traversable_iou"].as_f64().unwrap_or(0.0),
            r["mean_iou"].as_f64().unwrap_or(0.0)
        )
    };
    let mut t = String::new();
    if let Some(input) = m["input"].as_str() {
        t.push_str(&format!("input: {input}\n"));
    }
    t.push_str(&format!("{:<34} {:>8} {:>8} {:>8}\n", "traversability IoU (%)", "untrav.", "trav.", "mean"));
    t.push_str(&format!("reprojection, {} pixels:\n", m["pixels"]));
    for (k, name) in [
        ("segmentation", "  single-frame segmentation"),
        ("traversability_mapping", "  traversability mapping"),
        ("semantic_traversability_mapping", "  semantic-traversability mapping"),
    ] {
        t.push_str(&row(name, &m[k]));
    }
    t.push_str(&format!("voxels, {} cells:\n", m["voxel"]["cells"]));
    for (k, name) in [
        ("segmentation", "  last network call per cell"),
        ("traversability_mapping", "  traversability mapping"),
        ("semantic_traversability_mapping", "  semantic-traversability mapping"),
    ] {
        t.push_str(&row(name, &m["voxel"][k]));
    }
    t.push_str(&format!(
        "semantic mIoU (%): segmentation {:.2}, mapping {:.2}\n",
        m["semantic_miou"]["segmentation"].as_f64().unwrap_or(0.0),
        m["semantic_miou"]["mapping"].as_f64().unwrap_or(0.0)
    ));
    t.push_str(&format!(
        "mean traversability variance: without coupling {:.5}, with {:.5}\n",
        m["traversability_variance"]["traversability_mapping"].as_f64().unwrap_or(0.0),
        m["traversability_variance"]["semantic_traversability_mapping"].as_f64().unwrap_or(0.0)
    ));
    if m["friction"]["cells"].as_u64() == Some(0) {
        t.push_str("friction: no measurements in the input\n");
        return t;
    }
    t.push_str(&format!(
        "friction mean abs error: {:.4} (prior {:.4}) over {} cells\n",
        m["friction"]["mean_abs_error"].as_f64().unwrap_or(0.0),
        m["friction"]["prior_mean_abs_error"].as_f64().unwrap_or(0.0),
        m["friction"]["cells"]
    ));
    t
}
