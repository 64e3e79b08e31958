//! The batch nodes of the original (`kitti_node`, `tartanair_node`, the static
//! PCD node `bgkoctomap_semantics_node`): map a dataset from disk, described by
//! the private parameters (`dir`, `scan_num`, `format`, ... as in
//! `config/datasets/*.yaml`), publishing the markers after every scan, then
//! keep serving the map (markers, `~save_map`, `~reset`) until shut down.
//! The last scan's sensor pose goes out latched on `/tf_static` as
//! `frame_id → sensor`, so the map frame exists in TF for RViz.

use anyhow::{anyhow, Result};
use mlmap_core::Transform;

use crate::msg::geometry_msgs::TransformStamped;
use crate::msg::tf2_msgs::TFMessage;

use crate::params::node_config;
use crate::server::MapServer;

/// Runs a batch node whose dataset format defaults to `format`.
pub fn run(format: &str) -> Result<()> {
    let mut cfg = node_config()?;
    if !cfg.has("format") {
        cfg.load_str(&format!("format: {format}"), "the node's default format")?;
    }
    let scans = mlmap::dataset::open(&cfg)?;
    let map = mlmap::setup::new_map(&cfg)?;
    let (server, _services) = MapServer::start(map, &cfg, "odom")?;
    let mut tf = rosrust::publish::<TFMessage>("/tf_static", 1).map_err(|e| anyhow!("advertise /tf_static: {e}"))?;
    tf.set_latching(true);
    rosrust::ros_info!("{}: mapping {} ({} scans)", rosrust::name(), scans.describe(), scans.len());
    for i in 0..scans.len() {
        if !rosrust::is_ok() {
            break;
        }
        match scans.scan(i) {
            Ok(scan) => {
                server.insert(&scan, &format!("scan {i}"));
                if let Err(e) = tf.send(sensor_tf(server.frame(), &scan.to_map, scan.origin)) {
                    rosrust::ros_warn!("cannot publish the sensor pose: {e}");
                }
            }
            Err(e) => {
                rosrust::ros_err!("scan {i} skipped: {e}");
            }
        }
    }
    rosrust::ros_info!("{}: all scans mapped; serving the map", rosrust::name());
    rosrust::spin();
    Ok(())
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
