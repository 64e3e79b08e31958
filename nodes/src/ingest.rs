//! From a received cloud to a scan in the map frame: decode, look the
//! cloud's frame up in TF at its stamp (waiting up to a timeout), and take the
//! sensor origin from the sensor frame (the cloud's own frame by default).

use std::time::Duration;

use anyhow::{bail, Context, Result};
use mlmap_core::{Scan, Transform};

use crate::cloud::decode;
use crate::msg::sensor_msgs::PointCloud2;
use crate::tf::{frame_name, stamp_ns, TfListener};

/// How clouds are placed in the map.
#[derive(Clone, Debug)]
pub struct Placement {
    pub map_frame: String,
    /// Frame whose origin is the sensor position; `None`: the cloud's frame.
    pub sensor_frame: Option<String>,
    pub tf_timeout: Duration,
    /// How far outside TF's samples a stamp may be and still take the nearest one.
    pub tf_tolerance: Duration,
    /// Extra PointCloud2 fields kept as named scalar channels.
    pub scalar_fields: Vec<String>,
}

impl Placement {
    pub fn from_config(cfg: &mlmap::config::RawConfig, default_frame: &str, scalar_fields: Vec<String>) -> Self {
        Placement {
            map_frame: frame_name(cfg.str_or("frame_id", default_frame)).to_string(),
            sensor_frame: cfg.get("sensor_frame").and_then(|v| v.as_str()).filter(|s| !s.is_empty()).map(String::from),
            tf_timeout: Duration::from_secs_f64(cfg.f64_or("tf_timeout", 5.0).max(0.0)),
            tf_tolerance: Duration::from_secs_f64(cfg.f64_or("tf_tolerance", 0.0).max(0.0)),
            scalar_fields,
        }
    }
}

/// A short name of a cloud for log lines.
pub fn describe(cloud: &PointCloud2) -> String {
    let s = cloud.header.stamp;
    format!("cloud #{} (frame `{}`, stamp {}.{:09})", cloud.header.seq, cloud.header.frame_id, s.sec, s.nsec)
}

/// The scan of `cloud`, or why it cannot be used.
pub fn scan_of(cloud: &PointCloud2, tf: &TfListener, place: &Placement) -> Result<Scan> {
    scan_and_pose(cloud, tf, place).map(|(scan, _)| scan)
}

/// The scan of `cloud` and the sensor pose (map ← sensor frame).
pub fn scan_and_pose(cloud: &PointCloud2, tf: &TfListener, place: &Placement) -> Result<(Scan, Transform)> {
    let decoded = decode(cloud, &place.scalar_fields)?;
    if decoded.points.is_empty() {
        bail!("the cloud is empty");
    }
    let time = stamp_ns(cloud.header.stamp);
    let frame = frame_name(&cloud.header.frame_id);
    if frame.is_empty() {
        bail!("the cloud has no frame_id");
    }
    let to_map = tf
        .lookup(&place.map_frame, frame, time, place.tf_timeout, place.tf_tolerance)
        .context("no transform for the cloud")?;
    let pose = match &place.sensor_frame {
        None => to_map,
        Some(sensor) => tf
            .lookup(&place.map_frame, sensor, time, place.tf_timeout, place.tf_tolerance)
            .context("no transform for the sensor frame")?,
    };
    let origin = pose.translation();
    let scan = Scan { points: decoded.points, to_map, origin, labels: decoded.labels, fields: decoded.fields };
    Ok((scan, pose))
}
