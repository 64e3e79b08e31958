//! `rosbag play` of LA3DM's sim_structured bag into `la3dm_server` (topic
//! remapped, TF from the bag's poses through `pose_to_tf`) gives the occupancy
//! markers of `mlmap run` on the same bag and parameters
//! (`config/datasets/sim_structured_bag.yaml`).

mod common;

use std::time::Duration;

use common::*;
use mlmap_nodes::msg::visualization_msgs::MarkerArray;

#[test]
fn bag_into_server_matches_offline_counts() {
    let Some(_guard) = master_or_skip("bag_into_server_matches_offline_counts") else { return };
    let Some(dir) = shared_data("la3dm-sim/sim_structured") else {
        mlmap_core::testing::skip(
            "bag_into_server_matches_offline_counts: ../shared/data/la3dm-sim/sim_structured is absent",
        );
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

    // `mlmap run` on the same bag: each cloud with the pose nearest to its stamp.
    let map = offline_map("config/methods/la3dm_bgkoctomap.yaml", "config/datasets/sim_structured_bag.yaml");
    assert_eq!(map.scans(), 12);
    let states = &map.summary().layers[0].states;
    let (want_occ, want_free) = (states["occupied"], states["free"]);
    let got_occ = settled_count(&occupied, Duration::from_secs(2), Duration::from_secs(60));
    let got_free = settled_count(&free, Duration::from_secs(2), Duration::from_secs(60));
    assert!(server.alive(), "la3dm_server died");
    eprintln!("occupied {got_occ} (offline {want_occ}), free {got_free} (offline {want_free})");
    assert_eq!((got_occ, got_free), (want_occ, want_free));
}
