//! `mlmap_node` killed with SIGKILL at 30 seeded moments while clouds stream
//! in and it autosaves: after every kill the map file is a complete map (no
//! temporary file beside it, never fewer scans than before), and a node
//! resumed from the last autosave ends with the map an uninterrupted run from
//! that autosave gives.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use common::*;
use mlmap_core::testing::fuzz::Rng;
use mlmap_core::{Map, Scan, Transform};
use mlmap_nodes::cloud::{decode, encode};
use mlmap_nodes::msg::geometry_msgs::TransformStamped;
use mlmap_nodes::msg::sensor_msgs::PointCloud2;
use mlmap_nodes::msg::tf2_msgs::TFMessage;

const TRIALS: usize = 30;
const NODE: &str = "/test_kill_node";
const CLOUDS: &str = "/test_kill/cloud";

/// A 2 m × 1 m patch of 200 points at height 0.5, starting at `x`.
fn patch(x: f32) -> Vec<[f32; 3]> {
    (0..200).map(|i| [x + (i % 20) as f32 * 0.1, 1.0 + (i / 20) as f32 * 0.1, 0.5]).collect()
}

fn cloud(x: f32, stamp: rosrust::Time) -> PointCloud2 {
    encode("lidar", stamp, &patch(x), &[("label", &[2.0; 200])])
}

fn send_tf(tf: &rosrust::Publisher<TFMessage>, stamp: rosrust::Time) {
    let mut t = TransformStamped::default();
    t.header.frame_id = "map".into();
    t.header.stamp = stamp;
    t.child_frame_id = "lidar".into();
    t.transform.rotation.w = 1.0;
    tf.send(TFMessage { transforms: vec![t] }).unwrap();
}

fn start_node() -> Proc {
    Proc::spawn(env!("CARGO_BIN_EXE_mlmap_node"), &["__name:=test_kill_node", &format!("cloud_in:={CLOUDS}")])
}

/// Names in the folder, sorted.
fn listing(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

/// Sends a TF and a cloud every 100 ms until `stop`, to whatever node listens.
fn stream(stop: Arc<AtomicBool>) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let clouds = rosrust::publish::<PointCloud2>(CLOUDS, 10).unwrap();
        let tf = rosrust::publish::<TFMessage>("/tf", 10).unwrap();
        let mut n = 0u32;
        while !stop.load(Ordering::Relaxed) {
            let stamp = rosrust::now();
            send_tf(&tf, stamp);
            std::thread::sleep(Duration::from_millis(50));
            clouds.send(cloud((n % 40) as f32 * 0.5, stamp)).unwrap();
            n += 1;
            std::thread::sleep(Duration::from_millis(50));
        }
    })
}

#[test]
fn a_node_killed_at_any_moment_leaves_a_complete_map_and_resumes_it_exactly() {
    let Some(_guard) = master_or_skip("a_node_killed_at_any_moment_leaves_a_complete_map_and_resumes_it_exactly")
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let map_file = dir.path().join("robot.mlmap");
    load_params(
        NODE,
        &["config/methods/semantic_bki.yaml"],
        &[
            ("num_class", "4"),
            ("publish_period", "0"),
            ("tf_timeout", "0.3"),
            ("topic", "/test_kill/semantic"),
            ("map_file", map_file.to_str().unwrap()),
            ("autosave_period", "0.2"),
            ("resume", "true"),
        ],
    );

    let stop = Arc::new(AtomicBool::new(false));
    let streamer = stream(Arc::clone(&stop));
    let mut rng = Rng::new(0x6b69_6c6c);
    let (mut scans, mut kills_over_a_map) = (0, 0);
    for trial in 0..TRIALS {
        let mut node = start_node();
        // Anywhere from start-up (before the first autosave) to a few autosaves in.
        std::thread::sleep(Duration::from_millis(200 + rng.below(2800) as u64));
        assert!(node.alive(), "trial {trial}: the node died by itself");
        node.child.kill().unwrap();
        node.child.wait().unwrap();

        let names = listing(dir.path());
        if names.is_empty() {
            assert_eq!(scans, 0, "trial {trial}: the map file vanished");
            continue;
        }
        assert_eq!(names, ["robot.mlmap"], "trial {trial}: more than the map in the folder");
        let map = mlmap::setup::load_map(&map_file).unwrap_or_else(|e| panic!("trial {trial}: {e:#}"));
        assert!(map.scans() >= scans, "trial {trial}: {} scans after {scans}", map.scans());
        scans = map.scans();
        kills_over_a_map += 1;
    }
    stop.store(true, Ordering::Relaxed);
    streamer.join().unwrap();
    eprintln!("{TRIALS} kills: {kills_over_a_map} over an autosaved map, which reached {scans} scans");
    assert!(kills_over_a_map >= TRIALS / 2, "only {kills_over_a_map} kills came after an autosave");
    assert!(scans > 0, "no trial mapped a cloud");

    // The last autosave, resumed: three clouds, one at a time, then a save.
    let last = mlmap::setup::load_map(&map_file).unwrap();
    let mut node = start_node();
    wait_for_node(NODE, Duration::from_secs(20));
    let clouds = rosrust::publish::<PointCloud2>(CLOUDS, 10).unwrap();
    let tf = rosrust::publish::<TFMessage>("/tf", 10).unwrap();
    clouds.wait_for_subscribers(Some(Duration::from_secs(10))).unwrap();
    tf.wait_for_subscribers(Some(Duration::from_secs(10))).unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let saved_scans = || mlmap::setup::load_map(&map_file).map(|m| m.scans()).unwrap_or(0);
    let mut sent = Vec::new();
    for k in 0..3u64 {
        let stamp = rosrust::now();
        send_tf(&tf, stamp);
        std::thread::sleep(Duration::from_millis(200));
        let c = cloud(30.0 + k as f32 * 2.0, stamp);
        clouds.send(c.clone()).unwrap();
        sent.push(c);
        let deadline = Instant::now() + Duration::from_secs(20);
        while saved_scans() < last.scans() + k + 1 && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(50));
        }
        assert_eq!(saved_scans(), last.scans() + k + 1, "cloud {k} after the resume was not autosaved");
    }
    assert!(call_service(&format!("{NODE}/save_map")).contains("success: True"));
    assert!(node.alive(), "the resumed node died");
    let live = mlmap::setup::load_map(&map_file).unwrap();

    let mut offline: Map = last;
    for c in &sent {
        let decoded = decode(c, &[]).unwrap();
        let scan = Scan {
            points: decoded.points,
            to_map: Transform::default(),
            origin: [0.0; 3],
            labels: decoded.labels,
            fields: decoded.fields,
        };
        offline.insert(&scan).unwrap();
    }
    assert_same_maps(&live, &offline);
}
