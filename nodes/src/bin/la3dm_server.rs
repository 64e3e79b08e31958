//! `la3dm_server`: the LA3DM occupancy server. Subscribes to
//! `/velodyne_points` (remap it), transforms each cloud into `frame_id`
//! (default `/map`) with TF (waiting up to `tf_timeout`, 5 s), and maps it
//! into an occupancy layer; publishes `/occupied_cells_vis_array` (`topic`)
//! and `/free_cells_vis_array` (`topic_free`).
//!
//! As the original, a cloud is mapped only if the sensor moved more than
//! `min_translation` (0.1 m) or turned more than `min_rotation` (0.2 rad)
//! since the last mapped cloud, and only if more than 5 points are left
//! after downsampling.

use std::sync::Mutex;

use mlmap_core::{prepare, Transform};
use mlmap_nodes::ingest::{describe, scan_and_pose, Placement};
use mlmap_nodes::msg::sensor_msgs::PointCloud2;
use mlmap_nodes::{params, run_node, server::MapServer, tf::TfListener};

/// Fewest downsampled points a cloud needs (the original skips ≤ 5).
const MIN_POINTS: usize = 6;

fn moved(last: &Transform, now: &Transform, min_translation: f64, min_rotation: f64) -> bool {
    let (a, b) = (last.translation(), now.translation());
    let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    d > min_translation || last.rotation_angle_to(now) > min_rotation
}

fn main() {
    run_node("la3dm_server", || {
        let mut cfg = params::node_config()?;
        if !cfg.has("layers") {
            cfg.load_str("layers: [{type: occupancy}]", "la3dm_server default layers")?;
        }
        let map = mlmap::setup::new_map(&cfg)?;
        let (min_translation, min_rotation) = (cfg.f64_or("min_translation", 0.1), cfg.f64_or("min_rotation", 0.2));
        let (server, _services) = MapServer::start(map, &cfg, "map")?;
        let place = Placement::from_config(&cfg, "map", Vec::new());
        let tf = TfListener::new()?;
        let last_pose: Mutex<Option<Transform>> = Mutex::new(None);
        let _sub = rosrust::subscribe("/velodyne_points", 100, move |cloud: PointCloud2| {
            let what = describe(&cloud);
            let (scan, pose) = match scan_and_pose(&cloud, &tf, &place) {
                Ok(v) => v,
                Err(e) => {
                    rosrust::ros_err!("{what} dropped: {e:#}; the map is unchanged");
                    return;
                }
            };
            let mut last = last_pose.lock().expect("pose lock");
            if last.as_ref().is_some_and(|l| !moved(l, &pose, min_translation, min_rotation)) {
                rosrust::ros_info!("{what} skipped: the sensor has not moved enough");
                return;
            }
            let mapped = server.update(|map| {
                let p = map.params();
                let prepared = match prepare(&scan, map.scans(), &p.prepare, &p.geometry) {
                    Ok(prepared) => prepared,
                    Err(e) => return (Err(e.to_string()), false),
                };
                if prepared.hits.len() < MIN_POINTS {
                    return (Err(format!("only {} points after downsampling", prepared.hits.len())), false);
                }
                match map.insert_prepared(&prepared) {
                    Ok(_) => (Ok(()), true),
                    Err(e) => (Err(e.to_string()), false),
                }
            });
            match mapped {
                Ok(()) => *last = Some(pose),
                Err(e) => {
                    rosrust::ros_err!("{what} dropped: {e}; the map is unchanged");
                }
            }
        })
        .map_err(|e| anyhow::anyhow!("cannot subscribe to /velodyne_points: {e}"))?;
        rosrust::spin();
        Ok(())
    })
}
