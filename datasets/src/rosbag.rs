//! ROS 1 bags as datasets (`format: rosbag`): every `sensor_msgs/PointCloud2`
//! of one topic is a scan; the sensor origin comes from a
//! `geometry_msgs/PoseStamped` topic, the pose nearest to the cloud's stamp
//! (within `pose_tolerance`, as the live nodes' `tf_tolerance`).
//!
//! A cloud in the pose's own frame (LA3DM's bags: points already in `/map`)
//! is used as it is, with the pose's position as the origin; a cloud in any
//! other frame is taken to be in the sensor frame and transformed by the pose.
//! Bags are read with the `rosbag` crate (uncompressed, bz2 and lz4 chunks),
//! which maps the file into memory. Opening a bag reads its index and its
//! poses; each cloud is found by its chunk and decoded only when asked for,
//! so a multi-GB bag costs one chunk at a time.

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
    bag: RosBag,
    cloud_topic: String,
    /// Where each cloud is: its chunk's position in the file, and its place
    /// among the chunk's messages.
    clouds: Vec<(u64, usize)>,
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

/// Turns a panic inside the rosbag crate (it indexes past the end of a
/// truncated file, a recorder killed mid-write) into an error naming the bag.
fn guarded<T>(path: &Path, read: impl FnOnce() -> Result<T, DatasetError>) -> Result<T, DatasetError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(read)).unwrap_or_else(|panic| {
        let why = panic
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| panic.downcast_ref::<&str>().copied())
            .unwrap_or("unreadable records");
        Err(DatasetError::invalid(path, format!("truncated or corrupt bag ({why})")))
    })
}

impl RosBagSource {
    pub fn open(path: impl AsRef<Path>, options: BagOptions) -> Result<Self, DatasetError> {
        let path = path.as_ref().to_path_buf();
        guarded(&path.clone(), || Self::read(path, options))
    }

    fn read(path: PathBuf, options: BagOptions) -> Result<Self, DatasetError> {
        let bad = |m: String| DatasetError::invalid(&path, m);
        let bag = RosBag::new(&path).map_err(|e| DatasetError::Io { path: path.clone(), source: e })?;
        check_index_position(&path).map_err(bad)?;
        // Connections and chunk positions from the bag's index.
        let mut connections: HashMap<u32, (String, String)> = HashMap::new();
        let mut chunk_positions = Vec::new();
        for record in bag.index_records() {
            match record.map_err(|e| bad(format!("bad index record: {e}")))? {
                IndexRecord::Connection(c) => {
                    connections.insert(c.id, (c.topic.to_string(), c.tp.to_string()));
                }
                IndexRecord::ChunkInfo(info) => chunk_positions.push(info.chunk_pos),
                IndexRecord::IndexData(_) => {}
            }
        }
        chunk_positions.sort_unstable();
        let topics: HashMap<String, String> = connections.values().cloned().collect();
        let cloud_topic = pick_topic(&path, &topics, &options.cloud_topic, CLOUD_TYPE)?;
        let pose_topic = pick_topic(&path, &topics, &options.pose_topic, POSE_TYPE)?;
        let on = |conn_id: u32, topic: &str| connections.get(&conn_id).is_some_and(|(t, _)| t == topic);
        let (mut clouds, mut poses) = (Vec::new(), Vec::new());
        for &chunk_pos in &chunk_positions {
            let chunk = read_chunk(&path, &bag, chunk_pos).map_err(bad)?;
            for (place, message) in chunk.messages().enumerate() {
                let MessageRecord::MessageData(m) = message.map_err(|e| bad(format!("bad message record: {e}")))?
                else {
                    continue;
                };
                if on(m.conn_id, &cloud_topic) {
                    clouds.push((chunk_pos, place));
                } else if on(m.conn_id, &pose_topic) {
                    let pose = parse_ros_pose(m.data)
                        .map_err(|e| bad(format!("pose {} on {pose_topic}: {e}", poses.len())))?;
                    poses.push(pose);
                }
            }
        }
        if let Some(n) = options.scan_num {
            clouds.truncate(n);
        }
        poses.sort_by_key(|p| p.1);
        Ok(RosBagSource { path, bag, cloud_topic, clouds, poses, options })
    }

    /// Cloud `i`, decoded from its chunk.
    fn cloud(&self, i: usize, &(chunk_pos, place): &(u64, usize)) -> Result<PointCloud2, DatasetError> {
        let bad = |m: String| DatasetError::invalid(&self.path, format!("cloud {i} on {}: {m}", self.cloud_topic));
        let chunk = read_chunk(&self.path, &self.bag, chunk_pos).map_err(bad)?;
        match chunk.messages().nth(place) {
            Some(Ok(MessageRecord::MessageData(m))) => parse_ros(m.data).map_err(bad),
            Some(Err(e)) => Err(bad(format!("bad message record: {e}"))),
            _ => Err(bad("the chunk changed since the bag was opened".into())),
        }
    }

    /// The pose nearest to `stamp`, if within the tolerance.
    fn pose_at(&self, stamp: i64) -> Option<&Pose> {
        let tolerance = (self.options.pose_tolerance.max(0.0) * 1e9) as i64;
        self.poses.iter().min_by_key(|p| (p.1 - stamp).abs()).filter(|p| (p.1 - stamp).abs() <= tolerance)
    }
}

/// `#ROSBAG V2.0\n`, before the bag header record.
const VERSION_LINE_LEN: u64 = 13;

/// A chunk may not decompress to more than this: the rosbag crate reserves
/// what the chunk's header says before decompressing (`rosbag record` writes
/// chunks of 768 KiB).
const MAX_CHUNK_BYTES: u64 = 256 << 20;

/// The chunk record at `pos` (a position from the bag's index).
fn read_chunk<'a>(path: &Path, bag: &'a RosBag, pos: u64) -> Result<rosbag::record_types::Chunk<'a>, String> {
    if let Some(size) = field_u64(&record_header(path, pos)?.0, "size") {
        if size > MAX_CHUNK_BYTES {
            return Err(format!("the chunk at byte {pos} says it holds {size} bytes (at most {MAX_CHUNK_BYTES})"));
        }
    }
    let mut records = bag.chunk_records();
    records.seek(pos).map_err(|e| format!("chunk at byte {pos}: {e}"))?;
    match records.next() {
        Some(Ok(ChunkRecord::Chunk(chunk))) => Ok(chunk),
        Some(Err(e)) => Err(format!("bad chunk at byte {pos}: {e}")),
        _ => Err(format!("no chunk at byte {pos}, where the index says")),
    }
}

/// A record header's fields: (name, value).
type Fields = Vec<(Vec<u8>, Vec<u8>)>;

/// The header fields (`name`, value) of the record at `pos` and where the
/// record ends, read from the file (the rosbag crate keeps them private).
fn record_header(path: &Path, pos: u64) -> Result<(Fields, u64), String> {
    use std::io::{Read, Seek, SeekFrom};
    let unreadable = |e: std::io::Error| format!("record at byte {pos}: {e}");
    let mut file = std::fs::File::open(path).map_err(unreadable)?;
    file.seek(SeekFrom::Start(pos)).map_err(unreadable)?;
    let mut word = [0u8; 4];
    file.read_exact(&mut word).map_err(unreadable)?;
    let header_len = u32::from_le_bytes(word);
    // The records read here (bag header, chunk) hold a few short fields.
    if header_len > 4096 {
        return Err(format!("record at byte {pos}: a header of {header_len} bytes"));
    }
    let mut header = vec![0u8; header_len as usize];
    file.read_exact(&mut header).map_err(unreadable)?;
    file.read_exact(&mut word).map_err(unreadable)?;
    let end = pos + 8 + header_len as u64 + u32::from_le_bytes(word) as u64;
    let mut fields = Vec::new();
    let mut rest = &header[..];
    while rest.len() >= 4 {
        let n = u32::from_le_bytes(rest[..4].try_into().expect("4 bytes")) as usize;
        let Some(field) = rest.get(4..4 + n) else { break };
        if let Some(eq) = field.iter().position(|&b| b == b'=') {
            fields.push((field[..eq].to_vec(), field[eq + 1..].to_vec()));
        }
        rest = &rest[4 + n..];
    }
    Ok((fields, end))
}

fn field_u64(fields: &Fields, name: &str) -> Option<u64> {
    let (_, value) = fields.iter().find(|(n, _)| n == name.as_bytes())?;
    match value.len() {
        4 => Some(u32::from_le_bytes(value[..].try_into().ok()?) as u64),
        8 => Some(u64::from_le_bytes(value[..].try_into().ok()?)),
        _ => None,
    }
}

/// The index must lie after the bag header and within the file: a bag whose
/// recorder was killed before it wrote the index has none (and the rosbag
/// crate would index past the end).
fn check_index_position(path: &Path) -> Result<(), String> {
    let (fields, header_end) = record_header(path, VERSION_LINE_LEN)?;
    let len = std::fs::metadata(path).map_err(|e| e.to_string())?.len();
    match field_u64(&fields, "index_pos") {
        Some(index) if index < header_end || index > len => Err(format!(
            "truncated or unfinished bag: its index should be at byte {index}, the file has {len} bytes \
             (rosbag reindex repairs a bag whose recorder was killed)"
        )),
        _ => Ok(()),
    }
}

impl ScanSource for RosBagSource {
    fn len(&self) -> usize {
        self.clouds.len()
    }

    fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        let at = self.clouds.get(i).ok_or_else(|| DatasetError::ScanIndex {
            path: self.path.clone(),
            index: i,
            len: self.clouds.len(),
        })?;
        let cloud = guarded(&self.path, || self.cloud(i, at))?;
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
