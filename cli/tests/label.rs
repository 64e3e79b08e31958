//! `mlmap label`: self-supervised traversability labels on the synthetic world
//! and on SemanticKITTI 08 (skipped without the shared data).

mod common;

use std::path::Path;
use std::process::Command;

use mlmap_cli::label::{estimated_poses, run_config, split_sets, DriftModel, LabelOptions};
use mlmap_core::Transform;

fn synthetic_config(sets: &[&str]) -> mlmap::config::RawConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    mlmap::config::load(None, Some(&common::repo().join("config/datasets/synthetic.yaml")), &sets).expect("config")
}

fn mean(v: &serde_json::Value) -> f64 {
    v["mean_iou"].as_f64().expect("mean_iou is a number")
}

#[test]
fn synthetic_labels_reach_the_iou_and_write_their_files() {
    let dir = tempfile::tempdir().unwrap();
    let v = run_config(&synthetic_config(&[]), None, &LabelOptions::default(), dir.path()).expect("label run");

    // Headline: geometric labels, exact poses, default world.
    let exact = mean(&v["exact"]["geometric"]);
    assert_eq!(v["mean_iou"].as_f64(), Some(exact));
    eprintln!("exact-pose mean IoU {exact:.4}, estimated {:.4}", mean(&v["estimated"]["geometric"]));
    // Measured 0.915 (docs/benchmarks.md); the issue asks for at least 90 %.
    assert!(exact >= 0.90, "exact-pose mean IoU {exact}");
    for key in ["geometric", "pixel_semantic", "cell_semantic"] {
        let (e, s) = (mean(&v["exact"][key]), mean(&v["estimated"][key]));
        assert!(s <= e + 1e-12, "{key}: estimated poses {s} better than exact {e}");
        assert!(v["exact"][key]["untraversable_iou"].as_f64().unwrap() > 0.5);
        assert!(v["exact"][key]["traversable_iou"].as_f64().unwrap() > 0.8);
    }
    // The labels beat the simulated network's own traversability head.
    assert!(exact > mean(&v["network_only"]));
    assert!(v["drift"]["final_position_error_m"].as_f64().unwrap() > 0.0);

    for f in [
        "summary.json",
        "elevation.png",
        "traversability.png",
        "traversable.png",
        "traversability_estimated.png",
        "labels/000000.png",
        "labels/000019.png",
        "labels_geometric/000000.png",
        "labels_estimated/000000.png",
        "overlay/000000.png",
        "errors/000000.png",
    ] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
    }
    let labels = image::open(dir.path().join("labels/000005.png")).unwrap().into_luma8();
    assert_eq!(labels.dimensions(), (256, 192));
    assert!(labels.pixels().all(|p| matches!(p.0[0], 0 | 1 | 255)));
    assert!(labels.pixels().any(|p| p.0[0] == 1) && labels.pixels().any(|p| p.0[0] == 0));
    let listed = v["files"].as_array().unwrap();
    assert!(listed.iter().any(|f| f == "overlay/000000.png"));
}

#[test]
fn cli_json_prints_the_iou_keys() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_mlmap"))
        .current_dir(common::repo())
        .args(["label", "--dataset", "config/datasets/synthetic.yaml", "--set", "scan_num=4"])
        .args(["--set", "label.frame_images=false", "--json", "--out"])
        .arg(dir.path())
        .output()
        .expect("run mlmap");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json on stdout");
    for key in ["untraversable_iou", "traversable_iou", "mean_iou"] {
        let x = v[key].as_f64().unwrap_or_else(|| panic!("{key} missing: {v}"));
        assert!((0.0..=1.0).contains(&x));
    }
    assert!(dir.path().join("summary.json").is_file());
    assert!(dir.path().join("elevation.png").is_file());
    assert!(!dir.path().join("labels").exists());
}

#[test]
fn cli_rejects_unknown_label_options() {
    let err = split_sets(&["label.nope=1".to_string()]).unwrap_err().to_string();
    assert!(err.contains("label.nope"), "{err}");
    let (rest, o) =
        split_sets(&["scan_num=3".to_string(), "label.window=all".to_string(), "label.semantic=pixel".to_string()])
            .unwrap();
    assert_eq!(rest, vec!["scan_num=3".to_string()]);
    assert_eq!(o.window, None);
    assert_eq!(o.filter, mlmap_cli::label::SemanticFilter::Pixel);
}

#[test]
fn drift_is_seeded_grows_and_vanishes_without_noise() {
    let exact: Vec<Transform> = (0..30).map(|i| Transform::from_translation([i as f64 * 2.0, 0.0, 1.0])).collect();
    let a = estimated_poses(&exact, &DriftModel::default());
    let b = estimated_poses(&exact, &DriftModel::default());
    assert_eq!(a, b);
    assert_eq!(a[0], exact[0]);
    let err = |k: usize| {
        let (p, q) = (a[k].translation(), exact[k].translation());
        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
    };
    assert!(err(29) > 0.0);
    let other = estimated_poses(&exact, &DriftModel { seed: 2, ..DriftModel::default() });
    assert_ne!(a, other);
    let none = DriftModel { translation_per_m: 0.0, yaw_per_m: 0.0, tilt_per_m: 0.0, ..DriftModel::default() };
    for (e, x) in estimated_poses(&exact, &none).iter().zip(&exact) {
        for (a, b) in e.to_row_major().iter().zip(x.to_row_major()) {
            assert!((a - b).abs() < 1e-9);
        }
    }
}

#[test]
fn kitti_bev_iou_when_the_data_is_present() {
    let Some(_) = common::shared_data("semantickitti/sequences/08") else { return };
    let cfg = mlmap::config::load(None, Some(&common::repo().join("config/datasets/semantickitti.yaml")), &[])
        .expect("config");
    let dir = tempfile::tempdir().unwrap();
    let v = run_config(&cfg, None, &LabelOptions::default(), dir.path()).expect("label run");
    let m = mean(&v);
    eprintln!("KITTI 08 BEV mean IoU {m:.4}");
    // Measured 0.704 (docs/benchmarks.md).
    assert!(m > 0.6 && m <= 1.0, "{m}");
    assert!(v["gt_cells"].as_u64().unwrap() > 1000);
    for f in ["summary.json", "elevation.png", "traversability.png", "gt_traversability.png"] {
        assert!(Path::new(&dir.path().join(f)).is_file(), "{f} missing");
    }
}

#[test]
fn tartanair_frames_get_labels_when_the_data_is_present() {
    let Some(data) = common::shared_data("tartanair") else { return };
    let dir = tempfile::tempdir().unwrap();
    let yaml = dir.path().join("tartanair.yaml");
    std::fs::write(&yaml, format!("format: tartanair\ndir: {}\n", data.display())).unwrap();
    let out = dir.path().join("out");
    let v = mlmap_cli::label::run(&yaml, None, &[], &out).expect("label run");
    assert_eq!(v["frames"].as_u64(), Some(2));
    assert!(v.get("mean_iou").is_none(), "no ground truth in the shared frames");
    let labels = image::open(out.join("labels/000000.png")).unwrap().into_luma8();
    assert_eq!(labels.dimensions(), (640, 480));
    // The floor is seen: some pixels are traversable, the walls untraversable.
    assert!(labels.pixels().any(|p| p.0[0] == 1) && labels.pixels().any(|p| p.0[0] == 0));
    for f in ["overlay/000001.png", "elevation.png", "traversability.png", "summary.json"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
}

/// With an `image_2` folder, the KITTI grid is projected into the images: here
/// blank stand-in images (the shared data has none) with KITTI 08's calibration.
#[test]
fn kitti_labels_are_projected_into_image_2_when_it_exists() {
    let Some(seq) = common::shared_data("semantickitti/sequences/08") else { return };
    let dir = tempfile::tempdir().unwrap();
    let s = dir.path().join("seq");
    std::fs::create_dir_all(s.join("image_2")).unwrap();
    for f in ["velodyne", "labels", "predictions", "poses.txt", "calib.txt"] {
        std::os::unix::fs::symlink(seq.join(f), s.join(f)).unwrap();
    }
    for i in 0..3 {
        image::RgbImage::new(1241, 376).save(s.join(format!("image_2/{i:06}.png"))).unwrap();
    }
    let yaml = dir.path().join("kitti.yaml");
    std::fs::write(&yaml, "format: semantickitti\ndir: seq\nscan_num: 3\nnum_class: 20\nlabel_set: semantickitti\n")
        .unwrap();
    let out = dir.path().join("out");
    let v = mlmap_cli::label::run(&yaml, None, &[], &out).unwrap();
    assert_eq!(v["images"]["frames"], 3, "{}", v["images"]);
    let img = image::open(out.join("labels/000000.png")).unwrap().to_luma8();
    let count = |x: u8| img.pixels().filter(|p| p.0[0] == x).count();
    assert!(count(1) > 1000 && count(0) > 100, "traversable {} untraversable {}", count(1), count(0));
    // Sparse: most pixels have no LiDAR return.
    assert!(count(255) > img.pixels().count() / 2);
}
