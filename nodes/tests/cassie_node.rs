//! `cassie_node` maps labelled `sensor_msgs/PointCloud` messages placed with
//! TF: semantic markers without the classes the original drops, and
//! traversability markers from the second topic.

mod common;

use std::time::{Duration, Instant};

use common::*;
use mlmap_nodes::markers::cube_count;
use mlmap_nodes::msg::geometry_msgs::{Point32, TransformStamped};
use mlmap_nodes::msg::sensor_msgs::{ChannelFloat32, PointCloud};
use mlmap_nodes::msg::tf2_msgs::TFMessage;
use mlmap_nodes::msg::visualization_msgs::MarkerArray;

fn wait_nonempty(m: &Latest<MarkerArray>) -> MarkerArray {
    let deadline = Instant::now() + Duration::from_secs(30);
    while Instant::now() < deadline {
        if let Some(a) = m.get().filter(|a| cube_count(a) > 0) {
            return a;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    panic!("no markers");
}

#[test]
fn labelled_clouds_become_semantic_and_traversability_markers() {
    let Some(_guard) = master_or_skip("labelled_clouds_become_semantic_and_traversability_markers") else { return };
    let node = "/test_cassie_node";
    load_params(
        node,
        &["config/methods/bgkoctomap.yaml", "config/datasets/cassie.yaml"],
        &[("topic", "/test_cassie/semantic_map"), ("publish_period", "0"), ("frame_id", "odom")],
    );
    let semantic = Latest::<MarkerArray>::new("/test_cassie/semantic_map");
    let traversability = Latest::<MarkerArray>::new("/traversability_map");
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

    // A 2 m × 2 m patch on the ground 1 m below the sensor: half road (2), half car (7, dropped).
    let points: Vec<Point32> =
        (0..400).map(|i| Point32 { x: 1.0 + (i % 20) as f32 * 0.1, y: (i / 20) as f32 * 0.1, z: -1.0 }).collect();
    let cloud = |values: Vec<f32>| {
        let mut c = PointCloud { points: points.clone(), ..Default::default() };
        (c.header.frame_id, c.header.stamp) = ("velodyne".into(), stamp);
        c.channels = vec![ChannelFloat32 { name: "label".into(), values }];
        c
    };
    sem.send(cloud((0..400).map(|i| if i % 20 < 10 { 2.0 } else { 7.0 }).collect())).unwrap();
    trav.send(cloud(vec![1.0; 400])).unwrap();

    let s = wait_nonempty(&semantic);
    let t = wait_nonempty(&traversability);
    assert!(proc.alive());
    // Only road cells (cars are dropped), around z = 0 in odom (the sensor is 1 m up).
    let cubes = &s.markers[0];
    assert!(cubes.points.iter().all(|p| p.z.abs() < 0.5), "the cloud was not placed with TF");
    let road = [250.0 / 255.0, 250.0 / 255.0, 250.0 / 255.0];
    let is_road =
        |c: &&mlmap_nodes::msg::std_msgs::ColorRGBA| (c.r - road[0]).abs() < 1e-3 && (c.b - road[2]).abs() < 1e-3;
    assert!(cubes.colors.iter().all(|c| is_road(&c)), "a dropped class was mapped");
    assert!(t.markers[0].colors.iter().all(|c| c.g == 1.0 && c.r == 0.0), "traversable cells are green");
}
