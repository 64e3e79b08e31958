//! The camera front end end to end: `mlmap segment` on a folder of images,
//! RGB-D frames → map through `mlmap run` with `model:`, the demo with the
//! trained network, and the errors of bad inputs. The tests that run the
//! network skip (printing SKIPPED) when onnxruntime is not installed. They never
//! assume the committed model's exact outputs: they compare with the
//! `Segmenter` run directly, or check accuracy against honest lower bounds.

mod common;

use mlmap::core::TRAVERSABILITY;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use mlmap::frontend::Segmenter;
use mlmap::sim::{SyntheticConfig, SyntheticWorld};

fn mlmap(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mlmap")).current_dir(common::repo()).args(args).output().expect("run mlmap")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn model() -> PathBuf {
    common::repo().join("models").join("mtl_tiny.onnx")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 path")
}

/// Whether onnxruntime can be found; prints why the test is skipped otherwise.
fn runtime_available(test: &str) -> bool {
    match mlmap::frontend::runtime::locate_library() {
        Ok(_) => true,
        Err(e) => {
            mlmap::core::testing::skip(&format!("{test}: {e}"));
            false
        }
    }
}

/// A small world: 3 frames, a 96×72 camera.
fn small_world() -> SyntheticWorld {
    let mut c = SyntheticConfig { scans: 3, ..SyntheticConfig::default() };
    c.camera.width = 96;
    c.camera.height = 72;
    c.camera.fx = 60.0;
    c.camera.fy = 60.0;
    c.camera.cx = 47.5;
    c.camera.cy = 35.5;
    SyntheticWorld::generate(&c).expect("world")
}

/// The demo's frames of a 4-frame world, written into `dir/frames`.
fn demo_frames(dir: &Path) -> PathBuf {
    mlmap_cli::demo::run(dir, &["scan_num=4".into()]).expect("demo");
    dir.join("frames")
}

/// `mlmap segment` with the shipped model on `images`, into `out`.
fn segment(images: &Path, out: &Path, extra: &[&str]) -> Output {
    let model = model();
    let mut args = vec!["segment", "--model", s(&model), "--images", s(images), "--out", s(out)];
    args.extend_from_slice(extra);
    mlmap(&args)
}

#[test]
fn segment_writes_label_images_equal_to_the_segmenter() {
    if !runtime_available("segment_writes_label_images_equal_to_the_segmenter") {
        return;
    }
    let world = small_world();
    let images = tempfile::tempdir().unwrap();
    let out = tempfile::tempdir().unwrap();
    let mut inputs = Vec::new();
    for (i, name) in ["b_frame.png", "a_frame.png", "c_frame.jpg"].iter().enumerate() {
        let f = world.camera(i);
        let img = image::RgbImage::from_raw(f.rgbd.width as u32, f.rgbd.height as u32, f.rgbd.rgb.clone()).unwrap();
        let path = images.path().join(name);
        img.save(&path).unwrap();
        inputs.push(path);
    }
    std::fs::write(images.path().join("notes.txt"), "not an image").unwrap();
    let o = segment(images.path(), out.path(), &["--threads", "1", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON summary");
    assert_eq!(v["images"], 3);
    assert_eq!(v["stems"], serde_json::json!(["a_frame", "b_frame", "c_frame"]), "sorted by name");
    let histogram: u64 = v["classes"].as_array().unwrap().iter().map(|c| c["pixels"].as_u64().unwrap()).sum();
    assert_eq!(histogram, 3 * 96 * 72);
    assert!(v["ms_per_image"].as_f64().unwrap() > 0.0);

    let mut segmenter = Segmenter::load(&model(), 1).expect("model loads");
    for path in &inputs {
        let stem = path.file_stem().unwrap().to_str().unwrap();
        // Decode the file as the command does (the JPG is lossy).
        let rgb = image::open(path).unwrap().to_rgb8();
        let seg = segmenter.segment(rgb.as_raw(), 96, 72).unwrap();
        let semantic = image::open(out.path().join(format!("{stem}_semantic.png"))).unwrap();
        let semantic = semantic.as_luma8().expect("8-bit grey");
        assert_eq!(semantic.dimensions(), (96, 72));
        assert_eq!(semantic.as_raw(), &seg.classes, "{stem}: labels differ from the Segmenter's");
        let trav = image::open(out.path().join(format!("{stem}_traversability.png"))).unwrap();
        let trav = trav.as_luma8().expect("8-bit grey");
        assert_eq!(trav.dimensions(), (96, 72));
        for (g, p) in trav.as_raw().iter().zip(&seg.traversable_probability) {
            assert!((*g as f32 - 255.0 * p).abs() <= 0.51, "{stem}: grey {g} for P(traversable) {p}");
        }
        let overlay = image::open(out.path().join(format!("{stem}_overlay.png"))).unwrap();
        assert_eq!((overlay.width(), overlay.height()), (96, 72));
        assert!(overlay.as_rgb8().is_some());
    }
    assert!(!out.path().join("notes_semantic.png").exists());

    // Batched runs give the same labels (up to rounding ties of batched kernels).
    let batched = tempfile::tempdir().unwrap();
    let o = segment(images.path(), batched.path(), &["--batch", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for stem in ["a_frame", "b_frame", "c_frame"] {
        let read = |dir: &Path| image::open(dir.join(format!("{stem}_semantic.png"))).unwrap().to_luma8().into_raw();
        let (one, two) = (read(out.path()), read(batched.path()));
        let same = one.iter().zip(&two).filter(|(a, b)| a == b).count();
        assert!(same as f64 >= 0.999 * one.len() as f64, "{stem}: {same} of {} labels agree", one.len());
    }
}

#[test]
fn segment_rejects_bad_inputs_naming_them() {
    let empty = tempfile::tempdir().unwrap();
    let out = tempfile::tempdir().unwrap();
    let o = mlmap(&["segment", "--model", s(&model()), "--images", s(empty.path()), "--out", s(out.path())]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("no PNG or JPG images") && stderr(&o).contains(s(empty.path())), "{}", stderr(&o));

    let images = tempfile::tempdir().unwrap();
    let f = small_world().camera(0);
    image::RgbImage::from_raw(96, 72, f.rgbd.rgb).unwrap().save(images.path().join("good.png")).unwrap();
    let o = mlmap(&["segment", "--model", "no/such/model.onnx", "--images", s(images.path()), "--out", s(out.path())]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("no/such/model.onnx") && stderr(&o).contains("does not exist"), "{}", stderr(&o));

    if !runtime_available("segment_rejects_bad_inputs_naming_them (model-dependent part)") {
        return;
    }
    // A label set with fewer classes than the model.
    let set = images.path().join("three.yaml");
    std::fs::write(
        &set,
        "name: three\nclasses:\n  - {id: 0, name: none, color: [0, 0, 0]}\n  - {id: 1, name: a, color: [255, 0, 0]}\n  - {id: 2, name: b, color: [0, 255, 0]}\n",
    )
    .unwrap();
    let model = model();
    let args = ["segment", "--model", s(&model), "--images", s(images.path()), "--out", s(out.path())];
    let o = mlmap(&[&args[..], &["--label-set", s(&set)]].concat());
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("good.png") && e.contains("label set `three`") && e.contains("classes"), "{e}");

    // An unreadable image is named.
    std::fs::write(images.path().join("broken.png"), b"not a PNG").unwrap();
    let o = mlmap(&args);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("broken.png"), "{}", stderr(&o));
}

/// Majority class of the map's semantic layer at the points of every frame
/// versus `truth` (per point), over points with a labelled truth and an
/// occupied cell: returns (agreement, points).
fn map_agreement(
    map: &mlmap::core::Map,
    source: &dyn mlmap::datasets::ScanSource,
    truth_of: &dyn Fn(usize) -> Vec<u32>,
) -> (f64, u64) {
    let (l, grid) = map.layer("semantic").expect("a semantic layer");
    let geo = map.geometry();
    let (mut agree, mut n) = (0u64, 0u64);
    for i in 0..source.len() {
        let scan = source.scan(i).unwrap();
        let truth = truth_of(i);
        for (p, &t) in scan.map_points().iter().zip(&truth) {
            let Ok(c) = geo.cell_of_f32(*p) else { continue };
            let (b, li) = geo.locate(c);
            let v = l.value(grid.cell(b.key(), li).as_deref());
            if t == 0 || v.state != mlmap::core::CellState::Occupied {
                continue;
            }
            n += 1;
            agree += u64::from(v.class == Some(t));
        }
    }
    (agree as f64 / n.max(1) as f64, n)
}

#[test]
fn rgbd_frames_map_through_run_with_the_network() {
    let dir = tempfile::tempdir().unwrap();
    let frames = demo_frames(dir.path());
    let dataset = frames.join("dataset.yaml");
    for sub in ["rgb", "depth", "semantic", "traversability"] {
        assert!(frames.join(sub).join("000003.png").exists() || frames.join(sub).join("000003.npy").exists(), "{sub}");
    }
    let method = common::repo().join("config/methods/multilayer.yaml");

    // Without a model the label folders (the exact truth) are the input.
    let out = dir.path().join("truth_map");
    let o = mlmap(&["run", "--method", s(&method), "--dataset", s(&dataset), "--out", s(&out), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let cfg = mlmap::config::load(Some(&method), Some(&dataset), &[]).unwrap();
    let source = mlmap::dataset::open(&cfg).unwrap();
    assert_eq!(source.len(), 4);
    let map = mlmap::setup::load_map(&out.join("map.mlmap")).unwrap();
    let (agreement, n) = map_agreement(&map, source.as_ref(), &|i| source.ground_truth(i).unwrap().unwrap());
    assert!(n > 100_000 && agreement > 0.9, "truth-fed map agrees with the truth on {agreement} of {n} points");

    if !runtime_available("rgbd_frames_map_through_run_with_the_network") {
        return;
    }
    let out = dir.path().join("network_map");
    let set_model = format!("model={}", s(&model()));
    let o = mlmap(&[
        "run",
        "--method",
        s(&method),
        "--dataset",
        s(&dataset),
        "--set",
        &set_model,
        "--set",
        "model_threads=1",
        "--out",
        s(&out),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(summary["dataset"].as_str().unwrap().contains("labelled by the network"), "{summary}");
    let map = mlmap::setup::load_map(&out.join("map.mlmap")).unwrap();
    let cfg = mlmap::config::load(Some(&method), Some(&dataset), std::slice::from_ref(&set_model)).unwrap();
    let source = mlmap::dataset::open(&cfg).unwrap();
    // The map fuses the network's labels: it agrees with them...
    let (with_network, n) = map_agreement(&map, source.as_ref(), &|i| source.scan(i).unwrap().labels.unwrap());
    assert!(n > 100_000 && with_network > 0.85, "map agrees with the network on {with_network} of {n} points");
    // ...and, on the training world, with the exact truth well above chance (measured ~0.95 with the
    // committed model; a better model only raises it).
    let (with_truth, _) = map_agreement(&map, source.as_ref(), &|i| source.ground_truth(i).unwrap().unwrap());
    assert!(with_truth > 0.75, "map agrees with the truth on {with_truth}");
    // The network's traversability is in the scans.
    let t = source.scan(0).unwrap().fields.remove(TRAVERSABILITY).unwrap();
    assert!(t.iter().all(|p| (0.0..=1.0).contains(p)));
}

#[test]
fn rgbd_bad_inputs_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let frames = demo_frames(dir.path());
    let dataset = frames.join("dataset.yaml");
    let method = common::repo().join("config/methods/multilayer.yaml");
    let out = dir.path().join("out");
    let run = |sets: &[&str]| {
        let mut args = vec!["run", "--method", s(&method), "--dataset", s(&dataset), "--out", s(&out)];
        for x in sets {
            args.extend(["--set", x]);
        }
        mlmap(&args)
    };
    let o = run(&["model=no/such/net.onnx"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("no/such/net.onnx") && stderr(&o).contains("does not exist"), "{}", stderr(&o));

    let o = mlmap(&[
        "run",
        "--dataset",
        s(&common::repo().join("config/datasets/sim_structured.yaml")),
        "--set",
        "model=models/mtl_tiny.onnx",
        "--out",
        s(&out),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("`model`") && stderr(&o).contains("pcd"), "{}", stderr(&o));

    std::fs::remove_file(frames.join("depth").join("000002.npy")).unwrap();
    let o = run(&[]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("000002.npy"), "{}", stderr(&o));

    let yaml = std::fs::read_to_string(&dataset).unwrap().replace("fx: 160.0\n", "");
    std::fs::write(&dataset, yaml).unwrap();
    let o = run(&[]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("`fx`"), "{}", stderr(&o));
}

#[test]
fn the_demo_maps_the_networks_camera_frames() {
    if !runtime_available("the_demo_maps_the_networks_camera_frames") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let sets = vec!["scan_num=3".to_string(), format!("model={}", s(&model())), "model_threads=1".into()];
    let m = mlmap_cli::demo::run(dir.path(), &sets).unwrap().metrics;
    assert!(m["input"].as_str().unwrap().contains("network"), "{}", m["input"]);
    assert!(m["pixels"].as_u64().unwrap() > 50_000);
    for table in [&m, &m["voxel"]] {
        for row in ["segmentation", "traversability_mapping", "semantic_traversability_mapping"] {
            let v = table[row]["mean_iou"].as_f64().unwrap();
            assert!((0.0..=100.0).contains(&v), "{row}: {v}");
        }
    }
    // The trained network on its own training world is far better than chance.
    assert!(m["segmentation"]["mean_iou"].as_f64().unwrap() > 60.0, "{}", m["segmentation"]);
    assert_eq!(m["friction"]["cells"], 0, "the camera has no friction sensor");
    assert!(mlmap_cli::demo::table(&m).contains("camera frames labelled by the network"));
}

#[test]
fn the_rgbd_example_config_names_the_committed_model() {
    let cfg = common::config("multilayer.yaml", "rgbd_synthetic.yaml", &[]);
    assert_eq!(mlmap::dataset::format(&cfg).unwrap(), "rgbd");
    let model = cfg.path("model").expect("model");
    assert!(model.is_file(), "{} is missing", model.display());
    assert!(cfg.path("dir").unwrap().ends_with("demo_out/frames"));
}

#[test]
fn tartanair_frames_labelled_by_the_network_keep_the_readers_points() {
    if common::shared_data("tartanair").is_none()
        || !runtime_available("tartanair_frames_labelled_by_the_network_keep_the_readers_points")
    {
        return;
    }
    let plain = common::config("multilayer.yaml", "tartanair.yaml", &["stride=4"]);
    let model = format!("model={}", s(&model()));
    let labelled = common::config("multilayer.yaml", "tartanair.yaml", &["stride=4", &model, "model_threads=1"]);
    let (plain, labelled) = (mlmap::dataset::open(&plain).unwrap(), mlmap::dataset::open(&labelled).unwrap());
    let (a, b) = (plain.scan(0).unwrap(), labelled.scan(0).unwrap());
    assert!(a.len() > 1000);
    assert_eq!(a.len(), b.len(), "same pixels");
    for (p, q) in a.points.iter().zip(&b.points) {
        assert!((0..3).all(|k| (p[k] - q[k]).abs() <= 1e-5 * p[2].abs().max(1.0)), "{p:?} vs {q:?}");
    }
    assert_eq!(a.to_map, b.to_map);
    assert!(b.labels.as_ref().unwrap().iter().all(|&l| l < 256));
    assert_eq!(b.field(TRAVERSABILITY).unwrap().len(), a.len());
}

#[test]
fn the_synthetic_worlds_camera_is_labelled_by_the_network() {
    if !runtime_available("the_synthetic_worlds_camera_is_labelled_by_the_network") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (method, model) = (common::repo().join("config/methods/multilayer.yaml"), model());
    let dataset = common::repo().join("config/datasets/synthetic.yaml");
    let model = format!("model={}", s(&model));
    let out = dir.path().join("out");
    let o = mlmap(&[
        "run",
        "--json",
        "--method",
        s(&method),
        "--dataset",
        s(&dataset),
        "--set",
        &model,
        "--set",
        "scan_num=2",
        "--set",
        "stride=4",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON summary");
    let described = v["dataset"].as_str().unwrap_or_default();
    assert!(described.contains("camera") && described.contains("labelled by the network"), "{v}");
}
