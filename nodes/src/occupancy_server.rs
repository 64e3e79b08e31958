//! LA3DM's occupancy server (`la3dm_server`, `bgkoctomap_server`). Subscribes
//! to `/velodyne_points` (remap it), transforms each cloud into `frame_id`
//! (default `/map`) with TF (waiting up to `tf_timeout`, 5 s), and maps it
//! into an occupancy layer; publishes `/occupied_cells_vis_array` (`topic`)
//! and `/free_cells_vis_array` (`topic_free`).
//!
//! As the original, a cloud is mapped only if the sensor moved more than
//! `min_translation` (0.1 m) or turned more than `min_rotation` (0.2 rad)
//! since the last mapped cloud, and only if more than 5 points are left
//! after downsampling.

use std::sync::Mutex;

use anyhow::Result;
use mlmap::original::Executable;
use mlmap_core::{prepare, Transform};

use crate::ingest::{describe, scan_and_pose, Placement};
use crate::msg::sensor_msgs::PointCloud2;
use crate::{params, server::MapServer, tf::TfListener};

/// Fewest downsampled points a cloud needs (the original skips ≤ 5).
const MIN_POINTS: usize = 6;

fn moved(last: &Transform, now: &Transform, min_translation: f64, min_rotation: f64) -> bool {
    let (a, b) = (last.translation(), now.translation());
    let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    d > min_translation || last.rotation_angle_to(now) > min_rotation
}

/// Runs the server until shutdown.
pub fn run() -> Result<()> {
    let mut cfg = params::node_config()?;
    mlmap::original::apply(&mut cfg, Executable::Occupancy)?;
    let map = mlmap::setup::new_map(&cfg)?;
    let (min_translation, min_rotation) = (cfg.f64_or("min_translation", 0.1), cfg.f64_or("min_rotation", 0.2));
    let (server, _services) = MapServer::start(map, &cfg, "map")?;
    let place = Placement::from_config(&cfg, "map", Vec::new());
    let tf = TfListener::new()?;
    let last_pose: Mutex<Option<Transform>> = Mutex::new(None);
    let _sub = rosrust::subscribe("/velodyne_points", 100, move |cloud: PointCloud2| {
        let what = describe(&cloud);
        server.received();
        let (scan, pose) = match scan_and_pose(&cloud, &tf, &place) {
            Ok(v) => v,
            Err(e) => {
                server.dropped(&what, &e);
                return;
            }
        };
        let mut last = last_pose.lock().expect("pose lock");
        if last.as_ref().is_some_and(|l| !moved(l, &pose, min_translation, min_rotation)) {
            rosrust::ros_info!("{what} skipped: the sensor has not moved enough");
            server.stats().skipped();
            return;
        }
        let mapped = server.insert_with(&what, cloud.header.stamp, |map| {
            let p = map.params();
            let prepared = prepare(&scan, map.scans(), &p.prepare, &p.geometry).map_err(|e| e.to_string())?;
            if prepared.hits.len() < MIN_POINTS {
                return Err(format!("only {} points after downsampling", prepared.hits.len()));
            }
            map.insert_prepared(&prepared).map_err(|e| e.to_string())
        });
        if mapped {
            *last = Some(pose);
        }
    })
    .map_err(|e| anyhow::anyhow!("cannot subscribe to /velodyne_points: {e}"))?;
    rosrust::spin();
    Ok(())
}
