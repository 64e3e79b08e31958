//! `rosbag play` of LA3DM's sim_structured bag into `la3dm_server` (topic
//! remapped, TF from the bag's poses through `pose_to_tf`) gives the occupancy
//! markers of `mlmap run` on the same bag and parameters
//! (`config/datasets/sim_structured_bag.yaml`).

mod common;

use std::time::Duration;

use common::*;
use mlmap_io::export::{export, ExportOptions, Format};
use mlmap_nodes::msg::octomap_msgs::Octomap;
use octomap_bridge::OcTree;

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
    let occupied = Markers::new("/test_la3dm/occupied");
    let free = Markers::new("/test_la3dm/free");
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

/// The original flow: `la3dm_server.launch` (node type `bgkoctomap_server`,
/// static TFs, `/use_sim_time`, `bgkoctomap_large_map.yaml`), then
/// `rosbag play --clock` with the cloud topic remapped, no `bag:=`. The
/// markers match `mlmap run` on the bag with the same parameters.
#[test]
fn original_launch_and_rosbag_play_give_the_occupancy_map() {
    let Some(_guard) = master_or_skip("original_launch_and_rosbag_play_give_the_occupancy_map") else { return };
    let Some(dir) = shared_data("la3dm-sim/sim_structured") else {
        mlmap_core::testing::skip("original_launch_and_rosbag_play: ../shared/data/la3dm-sim/sim_structured is absent");
        return;
    };
    let occupied = Markers::new("/occupied_cells_vis_array");
    let free = Markers::new("/free_cells_vis_array");
    let octomap = Latest::<Octomap>::new("/octomap_binary");
    let _sim_time = GlobalParam::set("/use_sim_time", "true");
    let launched = std::fs::read_to_string(repo().join("launch/la3dm_server.launch")).unwrap();
    assert!(launched.contains(r#"type="$(arg method)_server""#) && launched.contains(r#"default="bgkoctomap""#));
    let mut server = launch("la3dm_server.launch");
    wait_for_node("/la3dm_server", Duration::from_secs(30));
    wait_for_node("/pose_to_tf", Duration::from_secs(30));
    std::thread::sleep(Duration::from_secs(1));
    let bag = dir.join("sim_structured.bag");
    run("rosbag", &["play", "-q", "--clock", "-r", "3", bag.to_str().unwrap(), "/selected_pc2_map:=/velodyne_points"]);

    let tmp = tempfile::tempdir().unwrap();
    let dataset = tmp.path().join("bag.yaml");
    let yaml = format!(
        "format: rosbag\nbag: {}\ncloud_topic: /selected_pc2_map\npose_topic: /robot_pose\npose_tolerance: 0.2\n",
        bag.display()
    );
    std::fs::write(&dataset, yaml).unwrap();
    let map = offline_map("config/methods/bgkoctomap_large_map.yaml", dataset.to_str().unwrap());
    let states = &map.summary().layers[0].states;
    let got_occ = settled_count(&occupied, Duration::from_secs(2), Duration::from_secs(60));
    let got_free = settled_count(&free, Duration::from_secs(2), Duration::from_secs(60));
    assert!(server.alive(), "roslaunch ended");
    eprintln!("occupied {got_occ} (offline {}), free {got_free} (offline {})", states["occupied"], states["free"]);
    assert!(got_occ > 1000 && got_free > 1000);
    assert_eq!((got_occ, got_free), (states["occupied"], states["free"]));

    // octomap_binary, decoded by liboctomap, is the tree `mlmap export --format bt` writes.
    let bt = tmp.path().join("offline.bt");
    export(&map, Format::Bt, &ExportOptions::default(), &bt).unwrap();
    let want = OcTree::read_bt(&bt).unwrap();
    let deadline = std::time::Instant::now() + Duration::from_secs(20);
    let decoded = loop {
        let m = octomap.get().expect("an octomap_binary message");
        let data: Vec<u8> = m.data.iter().map(|&b| b as u8).collect();
        let tree = OcTree::from_binary_data(&data, m.resolution).expect("liboctomap decodes octomap_binary");
        if tree.num_leaves() == want.num_leaves() || std::time::Instant::now() > deadline {
            assert!(
                m.binary && m.id == "OcTree" && m.header.frame_id == "map",
                "{} {} {}",
                m.binary,
                m.id,
                m.header.frame_id
            );
            break tree;
        }
        std::thread::sleep(Duration::from_millis(300));
    };
    assert_eq!(decoded.resolution(), want.resolution());
    assert_eq!(decoded.num_leaves(), want.num_leaves());
    assert_eq!(decoded.binary_data().unwrap(), want.binary_data().unwrap(), "the same tree, bit for bit");
}
