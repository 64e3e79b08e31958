//! `rosbag play` of LA3DM's sim_structured bag into `la3dm_server` (topic
//! remapped, TF from the bag's poses through `pose_to_tf`) gives the occupancy
//! markers of the offline map of the same scans and parameters.

mod common;

use std::time::Duration;

use common::*;
use mlmap_core::{Scan, Transform};
use mlmap_nodes::cloud::decode;
use mlmap_nodes::msg::geometry_msgs::PoseStamped;
use mlmap_nodes::msg::sensor_msgs::PointCloud2;
use mlmap_nodes::msg::visualization_msgs::MarkerArray;
use mlmap_nodes::tf::stamp_ns;
use rosbag::{ChunkRecord, MessageRecord, RosBag};
use rosrust::RosMsg;

/// The same scans mapped offline: each cloud of the bag with the pose nearest
/// to its stamp as the sensor origin (what TF gives the server with `tf_tolerance`).
fn offline_bag_map(bag: &std::path::Path) -> mlmap_core::Map {
    let mut topics = std::collections::HashMap::new();
    let (mut clouds, mut poses) = (Vec::new(), Vec::new());
    for rec in RosBag::new(bag).expect("bag").chunk_records() {
        let ChunkRecord::Chunk(chunk) = rec.expect("chunk") else { continue };
        for msg in chunk.messages() {
            match msg.expect("message") {
                MessageRecord::Connection(c) => {
                    topics.insert(c.id, c.topic.to_string());
                }
                MessageRecord::MessageData(m) => match topics[&m.conn_id].as_str() {
                    "/selected_pc2_map" => clouds.push(PointCloud2::decode(m.data).expect("cloud")),
                    "/robot_pose" => poses.push(PoseStamped::decode(m.data).expect("pose")),
                    _ => {}
                },
            }
        }
    }
    assert_eq!((clouds.len(), poses.len()), (12, 12));
    let root = repo();
    let cfg = mlmap::config::load(
        Some(&root.join("config/methods/la3dm_bgkoctomap.yaml")),
        Some(&root.join("config/datasets/sim_structured.yaml")),
        &[],
    )
    .unwrap();
    let mut map = mlmap::setup::new_map(&cfg).unwrap();
    for cloud in &clouds {
        let t = stamp_ns(cloud.header.stamp);
        let pose = poses.iter().min_by_key(|p| (stamp_ns(p.header.stamp) - t).abs()).unwrap();
        let p = &pose.pose.position;
        let points = decode(cloud, &[]).unwrap().points;
        let scan = Scan { points, to_map: Transform::default(), origin: [p.x, p.y, p.z], ..Default::default() };
        map.insert(&scan).unwrap();
    }
    map
}

#[test]
fn bag_into_server_matches_offline_counts() {
    let Some(_guard) = master_or_skip("bag_into_server_matches_offline_counts") else { return };
    let Some(dir) = shared_data("la3dm-sim/sim_structured") else {
        eprintln!("SKIPPED bag_into_server_matches_offline_counts: ../shared/data/la3dm-sim/sim_structured is absent");
        return;
    };
    let node = "/test_la3dm_server";
    load_params(
        node,
        &["config/methods/la3dm_bgkoctomap.yaml", "config/datasets/sim_structured.yaml"],
        &[
            ("sensor_frame", "velodyne"),
            ("tf_tolerance", "0.2"),
            ("publish_period", "0.2"),
            ("topic", "/test_la3dm/occupied"),
            ("topic_free", "/test_la3dm/free"),
        ],
    );
    let occupied = Latest::<MarkerArray>::new("/test_la3dm/occupied");
    let free = Latest::<MarkerArray>::new("/test_la3dm/free");
    let _pose = Proc::spawn(
        env!("CARGO_BIN_EXE_pose_to_tf"),
        &["__name:=test_pose_to_tf", "pose:=/robot_pose", "_child_frame:=velodyne"],
    );
    let mut server = Proc::spawn(
        env!("CARGO_BIN_EXE_la3dm_server"),
        &["__name:=test_la3dm_server", "/velodyne_points:=/selected_pc2_map"],
    );
    wait_for_node(node, Duration::from_secs(20));
    wait_for_node("/test_pose_to_tf", Duration::from_secs(20));
    std::thread::sleep(Duration::from_secs(1));
    let bag = dir.join("sim_structured.bag");
    run("rosbag", &["play", "-q", "-r", "3", bag.to_str().unwrap()]);

    let map = offline_bag_map(&bag);
    let states = &map.summary().layers[0].states;
    let (want_occ, want_free) = (states["occupied"], states["free"]);
    let got_occ = settled_count(&occupied, Duration::from_secs(2), Duration::from_secs(60));
    let got_free = settled_count(&free, Duration::from_secs(2), Duration::from_secs(60));
    assert!(server.alive(), "la3dm_server died");
    eprintln!("occupied {got_occ} (offline {want_occ}), free {got_free} (offline {want_free})");
    assert_eq!((got_occ, got_free), (want_occ, want_free));
}
