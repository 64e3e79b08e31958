//! ROS 1 bags as datasets (`format: rosbag`): every `sensor_msgs/PointCloud2`
//! of one topic is a scan; the sensor origin comes from a
//! `geometry_msgs/PoseStamped` topic, the pose nearest to the cloud's stamp
//! (within `pose_tolerance`, as the live nodes' `tf_tolerance`).
//!
//! A cloud in the pose's own frame (LA3DM's bags: points already in `/map`)
//! is used as it is, with the pose's position as the origin; a cloud in any
//! other frame is taken to be in the sensor frame and transformed by the pose.
//! Bags are read with the `rosbag` crate (uncompressed, bz2 and lz4 chunks).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use mlmap_core::{Scan, Transform};
use rosbag::{ChunkRecord, IndexRecord, MessageRecord, RosBag};

use crate::error::DatasetError;
use crate::pointcloud2::{decode, parse_ros, parse_ros_pose, PointCloud2, Pose};
use crate::source::ScanSource;

const CLOUD_TYPE: &str = "sensor_msgs/PointCloud2";
const POSE_TYPE: &str = "geometry_msgs/PoseStamped";

/// How to read a bag.
#[derive(Clone, Debug, Default)]
pub struct BagOptions {
    /// Cloud topic; default: the bag's only PointCloud2 topic.
    pub cloud_topic: Option<String>,
    /// Pose topic; default: the bag's only PoseStamped topic.
    pub pose_topic: Option<String>,
    /// Largest stamp difference between a cloud and its pose, seconds.
    pub pose_tolerance: f64,
    /// Use the first `scan_num` clouds only.
    pub scan_num: Option<usize>,
    /// PointCloud2 fields kept as named scalar channels.
    pub scalar_fields: Vec<String>,
}

/// The clouds and poses of a bag.
pub struct RosBagSource {
    path: PathBuf,
    cloud_topic: String,
    clouds: Vec<PointCloud2>,
    poses: Vec<Pose>,
    options: BagOptions,
}

/// The only topic of `ty`, or the asked one (which must have that type).
fn pick_topic(
    path: &Path,
    topics: &HashMap<String, String>,
    asked: &Option<String>,
    ty: &str,
) -> Result<String, DatasetError> {
    let of_type: Vec<&String> = topics.iter().filter(|(_, t)| t.as_str() == ty).map(|(n, _)| n).collect();
    let listing = || {
        let mut all: Vec<String> = topics.iter().map(|(n, t)| format!("{n} ({t})")).collect();
        all.sort();
        all.join(", ")
    };
    match asked {
        Some(name) => match topics.get(name) {
            Some(t) if t == ty => Ok(name.clone()),
            Some(t) => Err(DatasetError::invalid(path, format!("topic {name} has type {t}, not {ty}"))),
            None => Err(DatasetError::invalid(path, format!("no topic {name} in the bag (topics: {})", listing()))),
        },
        None if of_type.len() == 1 => Ok(of_type[0].clone()),
        None => {
            Err(DatasetError::invalid(path, format!("{} {ty} topics; name one (topics: {})", of_type.len(), listing())))
        }
    }
}

impl RosBagSource {
    pub fn open(path: impl AsRef<Path>, options: BagOptions) -> Result<Self, DatasetError> {
        let path = path.as_ref().to_path_buf();
        // The rosbag crate indexes past the end of a truncated file (a recorder
        // killed mid-write) and panics; that is a bad file, not a crash.
        let read = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| Self::read(path.clone(), options)));
        read.unwrap_or_else(|panic| {
            let why = panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("unreadable records");
            Err(DatasetError::invalid(&path, format!("truncated or corrupt bag ({why})")))
        })
    }

    fn read(path: std::path::PathBuf, options: BagOptions) -> Result<Self, DatasetError> {
        let bad = |m: String| DatasetError::invalid(&path, m);
        let bag = RosBag::new(&path).map_err(|e| DatasetError::Io { path: path.clone(), source: e })?;
        // Connections from the bag's index, then only the two topics' payloads.
        let mut connections: HashMap<u32, (String, String)> = HashMap::new();
        for record in bag.index_records() {
            if let IndexRecord::Connection(c) = record.map_err(|e| bad(format!("bad index record: {e}")))? {
                connections.insert(c.id, (c.topic.to_string(), c.tp.to_string()));
            }
        }
        let topics: HashMap<String, String> = connections.values().cloned().collect();
        let cloud_topic = pick_topic(&path, &topics, &options.cloud_topic, CLOUD_TYPE)?;
        let pose_topic = pick_topic(&path, &topics, &options.pose_topic, POSE_TYPE)?;
        let (mut clouds, mut poses) = (Vec::new(), Vec::new());
        for record in bag.chunk_records() {
            let ChunkRecord::Chunk(chunk) = record.map_err(|e| bad(format!("bad chunk: {e}")))? else { continue };
            for message in chunk.messages() {
                let MessageRecord::MessageData(m) = message.map_err(|e| bad(format!("bad message record: {e}")))?
                else {
                    continue;
                };
                let Some((topic, _)) = connections.get(&m.conn_id) else { continue };
                if *topic == cloud_topic {
                    let cloud =
                        parse_ros(m.data).map_err(|e| bad(format!("cloud {} on {topic}: {e}", clouds.len())))?;
                    clouds.push(cloud);
                } else if *topic == pose_topic {
                    poses.push(
                        parse_ros_pose(m.data).map_err(|e| bad(format!("pose {} on {topic}: {e}", poses.len())))?,
                    );
                }
            }
        }
        if let Some(n) = options.scan_num {
            clouds.truncate(n);
        }
        poses.sort_by_key(|p| p.1);
        Ok(RosBagSource { path, cloud_topic, clouds, poses, options })
    }

    /// The pose nearest to `stamp`, if within the tolerance.
    fn pose_at(&self, stamp: i64) -> Option<&Pose> {
        let tolerance = (self.options.pose_tolerance.max(0.0) * 1e9) as i64;
        self.poses.iter().min_by_key(|p| (p.1 - stamp).abs()).filter(|p| (p.1 - stamp).abs() <= tolerance)
    }
}

impl ScanSource for RosBagSource {
    fn len(&self) -> usize {
        self.clouds.len()
    }

    fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        let cloud = self.clouds.get(i).ok_or_else(|| DatasetError::ScanIndex {
            path: self.path.clone(),
            index: i,
            len: self.clouds.len(),
        })?;
        let what = format!("cloud {i} on {} (stamp {:.3} s)", self.cloud_topic, cloud.stamp_ns as f64 * 1e-9);
        let decoded = decode(&cloud.view(), &self.options.scalar_fields)
            .map_err(|e| DatasetError::invalid(&self.path, format!("{what}: {e}")))?;
        let (frame, _, position, orientation) = self.pose_at(cloud.stamp_ns).ok_or_else(|| {
            DatasetError::invalid(
                &self.path,
                format!("{what}: no pose within {} s of its stamp (pose_tolerance)", self.options.pose_tolerance),
            )
        })?;
        let same_frame = frame.trim_start_matches('/') == cloud.frame_id.trim_start_matches('/');
        let to_map = if same_frame {
            Transform::default()
        } else {
            Transform::from_translation_quaternion(*position, *orientation)
        };
        Ok(Scan { points: decoded.points, to_map, origin: *position, labels: decoded.labels, fields: decoded.fields })
    }

    fn describe(&self) -> String {
        format!("ROS bag {} ({} clouds on {})", self.path.display(), self.clouds.len(), self.cloud_topic)
    }
}
