//! The batch nodes of the original (`kitti_node`, `tartanair_node`, the static
//! PCD nodes `bgkoctomap_semantics_node` and `bgkoctomap_static_node`): map a
//! dataset from disk, described by the private parameters (`dir`, `scan_num`,
//! `format`, ... as in `config/datasets/*.yaml`), publishing markers as the
//! scans go in, then keep serving the map (markers, `~save_map`, `~reset`,
//! `~stats`) until shut down. Without `layers:`, each builds what its original
//! builds ([`mlmap::original`]).
//!
//! Each scan's sensor pose goes out latched on `/tf_static` as
//! `frame_id → sensor`, so the map frame exists in TF for RViz. The semantic
//! static node also publishes each input scan on `/point_cloud` (green where
//! the label is above 1, else red, as the original), and a camera dataset's
//! RGB frame goes out on `/rgb_image`.

use anyhow::{anyhow, Result};
use mlmap::original::Executable;
use mlmap_core::{Scan, Transform};

use crate::cloud::encode;
use crate::msg::geometry_msgs::TransformStamped;
use crate::msg::sensor_msgs::{Image, PointCloud2};
use crate::msg::tf2_msgs::TFMessage;
use crate::params::node_config;
use crate::server::MapServer;

/// Runs the batch node of `exe`, whose dataset format defaults to `format`.
pub fn run(format: &str, exe: Executable) -> Result<()> {
    let mut cfg = node_config()?;
    if !cfg.has("format") {
        cfg.load_str(&format!("format: {format}"), "the node's default format")?;
    }
    let added = mlmap::original::apply(&mut cfg, exe)?;
    if !added.is_empty() {
        rosrust::ros_info!("{}: as the original {exe}: {}", rosrust::name(), added.trim().replace('\n', "; "));
    }
    let scans = mlmap::dataset::open(&cfg)?;
    let map = mlmap::setup::new_map(&cfg)?;
    let layers = map.layer_names().join(", ");
    let (server, _services) = MapServer::start(map, &cfg, "odom")?;
    let mut tf = rosrust::publish::<TFMessage>("/tf_static", 1).map_err(|e| anyhow!("advertise /tf_static: {e}"))?;
    tf.set_latching(true);
    let clouds = match exe {
        Executable::SemanticsStatic => Some(latched::<PointCloud2>("/point_cloud")?),
        _ => None,
    };
    let images = match exe {
        Executable::TartanAir => Some(latched::<Image>("/rgb_image")?),
        _ => None,
    };
    // A resumed map continues where its scans end.
    let first = server.with_map(|m| m.scans() as usize).min(scans.len());
    rosrust::ros_info!("{}: mapping {} ({} scans) into {layers}", rosrust::name(), scans.describe(), scans.len());
    for i in first..scans.len() {
        if !rosrust::is_ok() {
            break;
        }
        server.received();
        let scan = match scans.scan(i) {
            Ok(scan) => scan,
            Err(e) => {
                server.dropped(&format!("scan {i}"), &e);
                continue;
            }
        };
        let stamp = rosrust::now();
        if let Some(p) = &clouds {
            send(p, labelled_cloud(server.frame(), stamp, &scan), "/point_cloud");
        }
        if let Some(p) = &images {
            match scans.rgb(i) {
                Ok(Some(rgb)) => send(p, bgr_image(server.frame(), stamp, &rgb), "/rgb_image"),
                Ok(None) => {}
                Err(e) => {
                    rosrust::ros_warn!("scan {i}: no RGB frame for /rgb_image: {e}");
                }
            }
        }
        server.insert(&scan, &format!("scan {i}"), stamp);
        send(&tf, sensor_tf(server.frame(), &scan.to_map, scan.origin), "/tf_static");
    }
    rosrust::ros_info!("{}: all scans mapped; serving the map", rosrust::name());
    rosrust::spin();
    Ok(())
}

fn latched<T: rosrust::Message>(topic: &str) -> Result<rosrust::Publisher<T>> {
    let mut p = rosrust::publish::<T>(topic, 2).map_err(|e| anyhow!("cannot advertise {topic}: {e}"))?;
    p.set_latching(true);
    Ok(p)
}

fn send<T: rosrust::Message>(p: &rosrust::Publisher<T>, m: T, topic: &str) {
    if let Err(e) = p.send(m) {
        rosrust::ros_warn!("cannot publish {topic}: {e}");
    }
}

/// The scan in the map frame with PCL's packed `rgb`: green above label 1, red otherwise.
fn labelled_cloud(frame: &str, stamp: rosrust::Time, scan: &Scan) -> PointCloud2 {
    let points: Vec<[f32; 3]> = scan.points.iter().map(|&p| scan.to_map.apply_f32(p)).collect();
    let labels: Vec<f32> = match &scan.labels {
        Some(l) => l.iter().map(|&c| c as f32).collect(),
        None => vec![0.0; points.len()],
    };
    let rgb: Vec<f32> = labels.iter().map(|&l| f32::from_bits(if l > 1.0 { 0x00_ff00 } else { 0xff_0000 })).collect();
    encode(frame, stamp, &points, &[("rgb", &rgb), ("label", &labels)])
}

/// A frame as `sensor_msgs/Image` `bgr8`.
fn bgr_image(frame: &str, stamp: rosrust::Time, rgb: &mlmap_datasets::RgbImage) -> Image {
    let mut m = Image {
        height: rgb.height as u32,
        width: rgb.width as u32,
        encoding: "bgr8".into(),
        is_bigendian: 0,
        step: 3 * rgb.width as u32,
        data: rgb.rgb.chunks_exact(3).flat_map(|p| [p[2], p[1], p[0]]).collect(),
        ..Default::default()
    };
    m.header.frame_id = frame.to_string();
    m.header.stamp = stamp;
    m
}

/// `frame → sensor`: the scan's orientation at its sensor origin.
fn sensor_tf(frame: &str, to_map: &Transform, origin: [f64; 3]) -> TFMessage {
    let mut t = TransformStamped::default();
    t.header.frame_id = frame.to_string();
    t.header.stamp = rosrust::now();
    t.child_frame_id = "sensor".into();
    (t.transform.translation.x, t.transform.translation.y, t.transform.translation.z) =
        (origin[0], origin[1], origin[2]);
    let q = to_map.quaternion();
    (t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z, t.transform.rotation.w) =
        (q[0], q[1], q[2], q[3]);
    TFMessage { transforms: vec![t] }
}
