//! `cassie_node` maps labelled `sensor_msgs/PointCloud` messages placed with
//! TF into one map: semantic markers without the classes the original drops,
//! traversability from the second topic, and a semantic-traversability layer
//! with evidence coupled from the semantic cloud where no traversability cloud reached.

mod common;

use std::time::Duration;

use common::*;
use mlmap_core::CellState;
use mlmap_nodes::msg::geometry_msgs::{Point32, TransformStamped};
use mlmap_nodes::msg::sensor_msgs::{ChannelFloat32, PointCloud};
use mlmap_nodes::msg::tf2_msgs::TFMessage;

#[test]
fn labelled_clouds_become_semantic_and_traversability_markers() {
    let Some(_guard) = master_or_skip("labelled_clouds_become_semantic_and_traversability_markers") else { return };
    let node = "/test_cassie_node";
    let dir = tempfile::tempdir().unwrap();
    let saved = dir.path().join("cassie.mlmap");
    load_params(
        node,
        &["config/methods/bgkoctomap.yaml", "config/datasets/cassie.yaml"],
        &[
            ("topic", "/test_cassie/semantic_map"),
            ("publish_period", "0"),
            ("frame_id", "odom"),
            ("map_file", saved.to_str().unwrap()),
        ],
    );
    let semantic = Markers::new("/test_cassie/semantic_map");
    let traversability = Markers::new("/traversability_map");
    let coupled = Markers::new("/semantic_traversability_map");
    let mut proc = Proc::spawn(
        env!("CARGO_BIN_EXE_cassie_node"),
        &[
            "__name:=test_cassie_node",
            "/labeled_pointcloud:=/test_cassie/sem",
            "/labeled_pointcloud_traversability:=/test_cassie/trav",
        ],
    );
    wait_for_node(node, Duration::from_secs(20));
    let sem = rosrust::publish::<PointCloud>("/test_cassie/sem", 10).unwrap();
    let trav = rosrust::publish::<PointCloud>("/test_cassie/trav", 10).unwrap();
    let tf = rosrust::publish::<TFMessage>("/tf", 10).unwrap();
    for p in [&sem, &trav] {
        p.wait_for_subscribers(Some(Duration::from_secs(10))).unwrap();
    }
    tf.wait_for_subscribers(Some(Duration::from_secs(10))).unwrap();
    std::thread::sleep(Duration::from_millis(500));

    let stamp = rosrust::now();
    let mut t = TransformStamped::default();
    (t.header.frame_id, t.header.stamp, t.child_frame_id) = ("odom".into(), stamp, "velodyne".into());
    t.transform.translation.z = 1.0;
    t.transform.rotation.w = 1.0;
    tf.send(TFMessage { transforms: vec![t] }).unwrap();
    std::thread::sleep(Duration::from_millis(300));

    // Two 1 m × 2 m patches on the ground 1 m below the sensor: at x 1..2 road (2) with cars (7,
    // dropped), at x 3..4 building (5). The traversability cloud covers the road patch only.
    let patch = |x0: f32| -> Vec<Point32> {
        (0..200).map(|i| Point32 { x: x0 + (i % 10) as f32 * 0.1, y: (i / 10) as f32 * 0.1, z: -1.0 }).collect()
    };
    let cloud = |points: Vec<Point32>, values: Vec<f32>| {
        let mut c = PointCloud { points, ..Default::default() };
        (c.header.frame_id, c.header.stamp) = ("velodyne".into(), stamp);
        c.channels = vec![ChannelFloat32 { name: "label".into(), values }];
        c
    };
    let road_and_building = [patch(1.0), patch(3.0)].concat();
    let labels = (0..400)
        .map(|i| {
            if i >= 200 {
                5.0
            } else if i % 10 < 5 {
                2.0
            } else {
                7.0
            }
        })
        .collect();
    sem.send(cloud(road_and_building, labels)).unwrap();
    trav.send(cloud(patch(1.0), vec![1.0; 200])).unwrap();

    let s = semantic.wait_nonempty(Duration::from_secs(30));
    let t = traversability.wait_nonempty(Duration::from_secs(30));
    coupled.wait_nonempty(Duration::from_secs(30));
    assert!(proc.alive());
    // Only road and building cells (cars are dropped), around z = 0 in odom (the sensor is 1 m up).
    let cubes = s.cubes();
    assert!(cubes.iter().all(|(p, _)| p[2].abs() < 0.5), "the cloud was not placed with TF");
    let colour = |rgb: [f32; 3]| move |c: &[f32; 4]| (0..3).all(|k| (c[k] - rgb[k] / 255.0).abs() < 1e-3);
    let (road, building) = (colour([250.0, 250.0, 250.0]), colour([250.0, 128.0, 0.0]));
    assert!(cubes.iter().all(|(_, c)| road(c) || building(c)), "a dropped class was mapped");
    assert!(t.cubes().iter().all(|(_, c)| c[1] == 1.0 && c[0] == 0.0), "traversable cells are green");

    // One map: traversability only where the traversability cloud was; the coupled layer also
    // over the building, untraversable from the semantic evidence alone.
    assert!(call_service(&format!("{node}/save_map")).contains("success: True"));
    let map = mlmap::setup::load_map(&saved).unwrap();
    assert_eq!(map.layer_names(), ["semantic", "traversability", "semantic_traversability"]);
    assert_eq!(map.scans(), 2);
    let known = |layer: &str, x: (f64, f64)| -> Vec<f32> {
        let cells = map.cells_in_box(layer, [x.0, -0.5, -0.5], [x.1, 2.5, 0.5]).unwrap();
        cells.into_iter().filter(|(_, v)| v.state != CellState::Unknown).filter_map(|(_, v)| v.p).collect()
    };
    assert!(known("traversability", (2.9, 4.5)).is_empty(), "traversability evidence over the building");
    let over_building = known("semantic_traversability", (2.9, 4.5));
    assert!(over_building.len() > 50, "{} coupled cells over the building", over_building.len());
    assert!(over_building.iter().all(|&p| p < 0.5), "the building is untraversable: {over_building:?}");
    let over_road = known("semantic_traversability", (1.0, 2.0));
    assert!(!over_road.is_empty() && over_road.iter().all(|&p| p > 0.5), "the road is traversable");
}
