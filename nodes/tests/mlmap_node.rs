//! `mlmap play` of SemanticKITTI 08 into `mlmap_node` gives semantic and
//! traversability markers and, through `~save_map`, the offline map; malformed
//! clouds, clouds without TF and empty clouds are dropped and the node lives on.

mod common;

use std::process::Command;
use std::time::Duration;

use common::*;
use mlmap_core::Map;
use mlmap_nodes::cloud::encode;
use mlmap_nodes::msg::geometry_msgs::TransformStamped;
use mlmap_nodes::msg::sensor_msgs::PointCloud2;
use mlmap_nodes::msg::tf2_msgs::TFMessage;

const METHOD: &str = "config/methods/bgkoctomap.yaml";
const DATASET: &str = "config/datasets/semantickitti_multilayer.yaml";

fn occupied(map: &Map, layer: usize) -> usize {
    map.summary().layers[layer].states.get("occupied").copied().unwrap_or(0)
}

#[test]
fn play_semantickitti_into_node_and_save_the_offline_map() {
    let Some(_guard) = master_or_skip("play_semantickitti_into_node_and_save_the_offline_map") else { return };
    if shared_data("semantickitti/sequences/08").is_none() {
        mlmap_core::testing::skip(
            "play_semantickitti_into_node_and_save_the_offline_map: ../shared/data/semantickitti is absent",
        );
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let saved = dir.path().join("live.mlmap");
    let node = "/test_mlmap_node";
    load_params(
        node,
        &[METHOD, DATASET],
        // bgkoctomap.yaml names /occupied_cells_vis_array; MLM's dataset files set /semantic_map.
        &[
            ("sensor_frame", "sensor"),
            ("publish_period", "0.2"),
            ("topic", "/semantic_map"),
            ("map_file", saved.to_str().unwrap()),
        ],
    );
    let semantic = Markers::new("/semantic_map");
    let traversability = Markers::new("/traversability_map");
    let coupled = Markers::new("/semantic_traversability_map");
    let mut mapper =
        Proc::spawn(env!("CARGO_BIN_EXE_mlmap_node"), &["__name:=test_mlmap_node", "cloud_in:=/test_kitti/cloud"]);
    wait_for_node(node, Duration::from_secs(20));
    run(
        env!("CARGO_BIN_EXE_mlmap-play"),
        &["--method", METHOD, "--dataset", DATASET, "--topic", "/test_kitti/cloud", "--rate", "2", "__name:=test_play"],
    );

    let offline = offline_map(METHOD, DATASET);
    let want = occupied(&offline, 0);
    let got = settled_count(&semantic, Duration::from_secs(2), Duration::from_secs(90));
    assert!(mapper.alive(), "mlmap_node died");
    eprintln!("semantic markers {got}, offline occupied cells {want}");
    assert_eq!(got, want);
    let trav = traversability.cube_count();
    assert!(trav > 1000, "traversability markers: {trav}");
    assert!(coupled.cube_count() > 1000);

    let said = call_service(&format!("{node}/save_map"));
    assert!(said.contains("success: True"), "{said}");
    let live = mlmap::setup::load_map(&saved).unwrap();
    assert_same_maps(&live, &offline);
}

/// A 2 m × 1 m patch of 200 points at height 0.5, starting at `x`.
fn patch(x: f32) -> Vec<[f32; 3]> {
    (0..200).map(|i| [x + (i % 20) as f32 * 0.1, 1.0 + (i / 20) as f32 * 0.1, 0.5]).collect()
}

fn send_tf(tf: &rosrust::Publisher<TFMessage>, child: &str, stamp: rosrust::Time) {
    let mut t = TransformStamped::default();
    t.header.frame_id = "map".into();
    t.header.stamp = stamp;
    t.child_frame_id = child.into();
    t.transform.rotation.w = 1.0;
    tf.send(TFMessage { transforms: vec![t] }).unwrap();
}

#[test]
fn malformed_clouds_leave_the_node_alive_and_the_map_untouched() {
    let Some(_guard) = master_or_skip("malformed_clouds_leave_the_node_alive_and_the_map_untouched") else { return };
    let dir = tempfile::tempdir().unwrap();
    let saved = dir.path().join("after.mlmap");
    let node = "/test_robust_node";
    load_params(
        node,
        &["config/methods/semantic_bki.yaml"],
        &[
            ("num_class", "4"),
            ("tf_timeout", "0.5"),
            ("publish_period", "0"),
            ("topic", "/test_robust/semantic"),
            ("map_file", saved.to_str().unwrap()),
        ],
    );
    let markers = Markers::new("/test_robust/semantic");
    let mut mapper =
        Proc::spawn(env!("CARGO_BIN_EXE_mlmap_node"), &["__name:=test_robust_node", "cloud_in:=/test_robust/cloud"]);
    wait_for_node(node, Duration::from_secs(20));
    let clouds = rosrust::publish::<PointCloud2>("/test_robust/cloud", 100).unwrap();
    let tf = rosrust::publish::<TFMessage>("/tf", 100).unwrap();
    clouds.wait_for_subscribers(Some(Duration::from_secs(10))).unwrap();
    tf.wait_for_subscribers(Some(Duration::from_secs(10))).unwrap();
    std::thread::sleep(Duration::from_millis(500));

    let stamp = rosrust::now();
    send_tf(&tf, "lidar", stamp);
    std::thread::sleep(Duration::from_millis(200));
    let points = patch(1.0);
    let labels = vec![2.0f32; points.len()];
    let good = encode("lidar", stamp, &points, &[("label", &labels)]);

    let mut bad = Vec::new();
    let mut c = good.clone();
    c.point_step = 8; // fields beyond the point
    bad.push(c);
    let mut c = good.clone();
    c.fields.retain(|f| f.name != "z");
    bad.push(c);
    let mut c = good.clone();
    c.data.truncate(c.data.len() / 2);
    bad.push(c);
    bad.push(encode("lidar", stamp, &[], &[("label", &[])]));
    bad.push(encode("no_such_frame", stamp, &points, &[("label", &labels)]));
    let mut nan = points.clone();
    nan[3] = [f32::NAN; 3];
    bad.push(encode("lidar", stamp, &nan, &[("label", &vec![9.0; points.len()])])); // label 9 ≥ num_class 4
    for c in bad {
        clouds.send(c).unwrap();
    }
    std::thread::sleep(Duration::from_secs(2));
    assert!(mapper.alive(), "mlmap_node died on malformed input");
    let ping = Command::new("rosnode").args(["ping", "-c", "1", node]).output().unwrap();
    assert!(ping.status.success(), "rosnode ping: {}", String::from_utf8_lossy(&ping.stdout));

    clouds.send(good).unwrap();
    let deadline = std::time::Instant::now() + Duration::from_secs(20);
    while markers.cube_count() == 0 && std::time::Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(markers.cube_count() > 0, "the good cloud after the bad ones was not mapped");
    call_service(&format!("{node}/save_map"));
    let live = mlmap::setup::load_map(&saved).unwrap();
    assert_eq!(live.scans(), 1, "only the good cloud is in the map");
}

/// A node that autosaves and is killed (SIGKILL) continues its map when
/// restarted with `resume: true`: the map it starts from is the autosaved one,
/// and new clouds go on top of it.
#[test]
fn a_killed_node_resumes_its_autosaved_map() {
    let Some(_guard) = master_or_skip("a_killed_node_resumes_its_autosaved_map") else { return };
    let dir = tempfile::tempdir().unwrap();
    let map_file = dir.path().join("robot.mlmap");
    let node = "/test_resume_node";
    let params = |extra: &[(&str, &str)]| {
        let mut all = vec![
            ("num_class", "4"),
            ("publish_period", "0"),
            ("topic", "/test_resume/semantic"),
            ("map_file", map_file.to_str().unwrap()),
            ("autosave_period", "0.3"),
            ("resume", "true"),
        ];
        all.extend_from_slice(extra);
        load_params(node, &["config/methods/semantic_bki.yaml"], &all);
    };
    let start = || {
        let p = Proc::spawn(
            env!("CARGO_BIN_EXE_mlmap_node"),
            &["__name:=test_resume_node", "cloud_in:=/test_resume/cloud"],
        );
        wait_for_node(node, Duration::from_secs(20));
        p
    };
    // Publishers are made after the node is up, as a restarted node's subscriptions reach new ones.
    let send = |x: f32| {
        let clouds = rosrust::publish::<PointCloud2>("/test_resume/cloud", 10).unwrap();
        let tf = rosrust::publish::<TFMessage>("/tf", 10).unwrap();
        clouds.wait_for_subscribers(Some(Duration::from_secs(10))).unwrap();
        tf.wait_for_subscribers(Some(Duration::from_secs(10))).unwrap();
        std::thread::sleep(Duration::from_millis(500));
        let stamp = rosrust::now();
        send_tf(&tf, "lidar", stamp);
        std::thread::sleep(Duration::from_millis(200));
        clouds.send(encode("lidar", stamp, &patch(x), &[("label", &[2.0; 200])])).unwrap();
        std::thread::sleep(Duration::from_millis(500));
    };
    let saved_scans = || mlmap::setup::load_map(&map_file).map(|m| m.scans()).unwrap_or(0);
    let wait_scans = |n: u64| {
        let deadline = std::time::Instant::now() + Duration::from_secs(20);
        while saved_scans() < n && std::time::Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(100));
        }
        assert_eq!(saved_scans(), n, "the autosave did not reach {n} scans");
    };

    params(&[]);
    let mut first = start();
    send(1.0);
    wait_scans(1);
    first.child.kill().unwrap(); // SIGKILL: no clean shutdown
    first.child.wait().unwrap();
    let autosaved = mlmap::setup::load_map(&map_file).unwrap();

    params(&[]);
    let mut second = start();
    let copy = dir.path().join("copy.mlmap");
    run("rosparam", &["set", &format!("{node}/map_file"), copy.to_str().unwrap()]);
    assert!(call_service(&format!("{node}/save_map")).contains("success: True"));
    assert_same_maps(&mlmap::setup::load_map(&copy).unwrap(), &autosaved);
    run("rosparam", &["set", &format!("{node}/map_file"), map_file.to_str().unwrap()]);
    send(3.0);
    wait_scans(2);
    assert!(second.alive(), "the resumed node died");
}
