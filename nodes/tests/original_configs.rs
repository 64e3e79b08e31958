//! The original's own launch and configuration files, run with `pkg="mlmap"`,
//! give the original's layer sets and topics, and the same map as `mlmap run`
//! with that layer set: MultiLayerMapping's `semantics_static.launch` with its
//! `bgkoctomap.yaml` and `sim_unstructured_annotated.yaml`, and `kitti_node`
//! in its LiDAR mode on SemanticKITTI 08.

mod common;

use std::path::Path;
use std::time::Duration;

use common::*;
use mlmap::original::Executable;
use mlmap_nodes::msg::sensor_msgs::{Image, PointCloud2};

/// MultiLayerMapping's method file, with its values (and its `free_thresh` typo).
const ORIGINAL_METHOD: &str =
    "topic: /occupied_cells_vis_array\nresolution: 0.1\nblock_depth: 3\nsf2: 10.0\nell: 0.3\n\
free_resolution: 0.5\nds_resolution: 0.1\nfree_thresh: free_thresh\noccupied_thresh: 0.7\nvar_thresh: 1000.0\n\
prior_A: 0.001\nprior_B: 0.001\n";
/// MultiLayerMapping's dataset file of the toy scans, with its values.
const ORIGINAL_TOY: &str = "scan_num: 12\nmax_range: 8\nmin_z: 0\nmax_z: 4.3\noriginal_size: true\npredict: false\n";

/// The map `mlmap run --original <exe>` makes of these files and overrides.
fn offline(method: &Path, dataset: &Path, exe: Executable, sets: &[String]) -> mlmap_core::Map {
    let mut cfg = mlmap::config::load(Some(method), Some(dataset), sets).expect("config");
    mlmap::original::apply(&mut cfg, exe).expect("original defaults");
    let mut map = mlmap::setup::new_map(&cfg).expect("map");
    let scans = mlmap::dataset::open(&cfg).expect("dataset");
    for i in 0..scans.len() {
        map.insert(&scans.scan(i).expect("scan")).expect("insert");
    }
    map
}

#[test]
fn original_static_launch_gives_the_semantic_and_coupled_maps() {
    let Some(_guard) = master_or_skip("original_static_launch_gives_the_semantic_and_coupled_maps") else { return };
    let Some(data) = shared_data("la3dm-sim/sim_unstructured_annotated") else {
        mlmap_core::testing::skip("original_static_launch: ../shared/data/la3dm-sim is absent");
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let (method, dataset) = (tmp.path().join("bgkoctomap.yaml"), tmp.path().join("sim_unstructured_annotated.yaml"));
    std::fs::write(&method, ORIGINAL_METHOD).unwrap();
    std::fs::write(&dataset, ORIGINAL_TOY).unwrap();
    let semantic = Markers::new("/semantic_map");
    let coupled = Markers::new("/semantic_traversability_map");
    let input = Latest::<PointCloud2>::new("/point_cloud");
    let mut node = launch(&format!(
        "semantics_static.launch method_config:={} data_config:={}/ data:={}",
        tmp.path().display(),
        tmp.path().display(),
        data.parent().unwrap().display()
    ));
    wait_for_node("/la3dm_static", Duration::from_secs(30));
    let got = settled_count(&semantic, Duration::from_secs(3), Duration::from_secs(90));
    let got_coupled = settled_count(&coupled, Duration::from_secs(2), Duration::from_secs(30));
    assert!(node.alive(), "roslaunch ended");

    let saved = tmp.path().join("static.mlmap");
    run("rosparam", &["set", "/la3dm_static/map_file", saved.to_str().unwrap()]);
    assert!(call_service("/la3dm_static/save_map").contains("success: True"));
    let live = mlmap::setup::load_map(&saved).unwrap();
    assert_eq!(live.layer_names(), ["semantic", "semantic_traversability"]);
    assert_eq!(live.scans(), 12, "every scan mapped (4 classes, as the original static node)");
    let sets = [
        format!("dir={}", data.display()),
        "prefix=sim_unstructured_annotated".into(),
        "format=pcd".into(),
        format!("label_set={}", repo().join("config/labels/toy.yaml").display()),
    ];
    let want = offline(&method, &dataset, Executable::SemanticsStatic, &sets);
    assert_same_maps(&live, &want);
    let summary = want.summary();
    assert_eq!(got, summary.layers[0].states["occupied"], "semantic markers = OCCUPIED cells");
    assert!(got_coupled > 10_000, "semantic-traversability markers: {got_coupled}");
    // The input scans go out on /point_cloud (latched: the last one stays), coloured by label.
    let last = input.get().expect("a scan on /point_cloud");
    let scans = mlmap::datasets::PcdSequence::new(data.clone(), "sim_unstructured_annotated", 12);
    assert_eq!(last.width as usize, scans.scan(11).unwrap().points.len());
    assert!(last.fields.iter().any(|f| f.name == "rgb") && last.header.frame_id == "odom");
}

#[test]
fn kitti_node_lidar_mode_builds_the_three_maps_of_the_original() {
    let Some(_guard) = master_or_skip("kitti_node_lidar_mode_builds_the_three_maps_of_the_original") else { return };
    let Some(data) = shared_data("semantickitti/sequences/08") else {
        mlmap_core::testing::skip("kitti_node_lidar_mode: ../shared/data/semantickitti is absent");
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let method = tmp.path().join("bgkoctomap.yaml");
    std::fs::write(&method, ORIGINAL_METHOD).unwrap();
    let dataset = repo().join("config/datasets/semantickitti_08.yaml");
    let saved = tmp.path().join("kitti.mlmap");
    let node = "/test_kitti_node";
    load_params(
        node,
        &[method.to_str().unwrap(), dataset.to_str().unwrap()],
        &[("dir", data.to_str().unwrap()), ("map_file", saved.to_str().unwrap())],
    );
    let semantic = Markers::new("/semantic_map");
    let traversability = Markers::new("/traversability_map");
    let coupled = Markers::new("/semantic_traversability_map");
    let mut proc = Proc::spawn(env!("CARGO_BIN_EXE_kitti_node"), &["__name:=test_kitti_node"]);
    wait_for_node(node, Duration::from_secs(20));
    let got = settled_count(&semantic, Duration::from_secs(3), Duration::from_secs(180));
    assert!(proc.alive(), "kitti_node died");
    assert!(traversability.cube_count() > 1000, "traversability markers: {}", traversability.cube_count());
    assert!(coupled.cube_count() > 1000, "semantic-traversability markers: {}", coupled.cube_count());

    assert!(call_service(&format!("{node}/save_map")).contains("success: True"));
    let live = mlmap::setup::load_map(&saved).unwrap();
    assert_eq!(live.layer_names(), ["semantic", "traversability", "semantic_traversability"]);
    let want = offline(&method, &dataset, Executable::Kitti, &[]);
    assert_eq!(want.scans(), 10);
    assert_same_maps(&live, &want);
    assert_eq!(got, want.summary().layers[0].states["occupied"]);
    let stats = call_service(&format!("{node}/stats")).replace('\\', "");
    assert!(stats.contains(r#""mapped":10"#) && stats.contains(r#""dropped":0"#), "{stats}");
}

/// `tartanair_node.launch` maps the shared TartanAir frames labelled by the
/// committed network and publishes each frame's picture on `/rgb_image`
/// (bgr8), as the original does.
#[test]
fn tartanair_node_publishes_each_frame_on_rgb_image() {
    let Some(_guard) = master_or_skip("tartanair_node_publishes_each_frame_on_rgb_image") else { return };
    let Some(data) = shared_data("tartanair") else {
        mlmap_core::testing::skip("tartanair_node: ../shared/data/tartanair is absent");
        return;
    };
    if let Err(e) = mlmap::frontend::runtime::locate_library() {
        mlmap_core::testing::skip(&format!("tartanair_node: {e}"));
        return;
    }
    let image = Latest::<Image>::new("/rgb_image");
    let semantic = Markers::new("/semantic_map");
    let mut node = launch("tartanair_node.launch");
    wait_for_node("/tartanair_node", Duration::from_secs(30));
    semantic.wait_nonempty(Duration::from_secs(120));
    assert!(node.alive(), "roslaunch ended");
    let got = image.get().expect("an image on /rgb_image");
    assert_eq!((got.width, got.height, got.encoding.as_str(), got.step), (640, 480, "bgr8", 1920));
    // The latched image is a frame's picture, its channels swapped to BGR.
    let frames = std::fs::read_dir(data.join("image_left")).unwrap().count();
    let rgb: Vec<u8> = got.data.chunks_exact(3).flat_map(|p| [p[2], p[1], p[0]]).collect();
    let matches = (0..frames).filter(|k| {
        let png = image::open(data.join(format!("image_left/{k:06}_left.png"))).unwrap().to_rgb8();
        png.into_raw() == rgb
    });
    assert_eq!(matches.count(), 1, "/rgb_image is not one of the frames");
}
