//! A small ROS bag v2.0 writer for tests: uncompressed chunks and the index
//! records `rosbag record` writes, enough for the `rosbag` crate and
//! [`mlmap_datasets::rosbag::RosBagSource`] to read the bag. A test file uses
//! it with `mod support;` (then `support::bag_writer::BagWriter`); that a
//! written bag opens and gives its points back is checked in `tests/fuzz.rs`
//! (`bag_writer_output_opens_and_gives_back_the_points`).
//!
//! ```ignore
//! let bag = BagWriter::new()
//!     .cloud("/points", &CloudMessage::xyz_label("velodyne", 1_000_000_000, &points, &labels))
//!     .pose("/pose", "map", 1_000_000_000, [1.0, 2.0, 0.5], [0.0, 0.0, 0.0, 1.0])
//!     .chunk_per_message()
//!     .finish(); // the file's bytes; `.write(path)` writes them
//! ```
//!
//! Layout (<http://wiki.ros.org/Bags/Format/2.0>): the version line, the bag
//! header record padded to 4096 bytes, then per chunk a chunk record (each
//! connection's record before its first message, then the message data
//! records) followed by one index data record per connection in it, and last
//! the index section: every connection record, then one chunk info record per
//! chunk. A record is `u32` header length, header, `u32` data length, data; a
//! header is a list of `u32` length + `name=value` fields.

use std::path::Path;

use super::ros_messages::{self, CloudMessage};

const VERSION_LINE: &[u8] = b"#ROSBAG V2.0\n";
/// `rosbag record` reserves this much for the bag header record, so it can be rewritten in place.
const BAG_HEADER_LEN: usize = 4096;

const OP_MESSAGE_DATA: u8 = 0x02;
const OP_BAG_HEADER: u8 = 0x03;
const OP_INDEX_DATA: u8 = 0x04;
const OP_CHUNK: u8 = 0x05;
const OP_CHUNK_INFO: u8 = 0x06;
const OP_CONNECTION: u8 = 0x07;

/// Collects messages, then lays them out as a bag.
#[derive(Clone, Debug)]
pub struct BagWriter {
    connections: Vec<Connection>,
    messages: Vec<Message>,
    messages_per_chunk: usize,
    pad_header: bool,
}

#[derive(Clone, Debug)]
struct Connection {
    topic: String,
    msg_type: String,
}

#[derive(Clone, Debug)]
struct Message {
    conn: u32,
    stamp_ns: u64,
    payload: Vec<u8>,
}

impl Default for BagWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl BagWriter {
    /// An empty bag whose messages all go into one chunk.
    pub fn new() -> Self {
        BagWriter { connections: Vec::new(), messages: Vec::new(), messages_per_chunk: usize::MAX, pad_header: true }
    }

    /// No padding after the bag header record (readers skip it, whatever its length): a
    /// fuzz seed whose mutations then land on records rather than on 4 KiB of spaces.
    pub fn unpadded_header(mut self) -> Self {
        self.pad_header = false;
        self
    }

    /// One chunk per message, as a recorder with a small chunk size writes big clouds.
    pub fn chunk_per_message(self) -> Self {
        self.messages_per_chunk(1)
    }

    /// At most `n` messages per chunk (in the order they were added).
    pub fn messages_per_chunk(mut self, n: usize) -> Self {
        assert!(n > 0, "a chunk holds at least one message");
        self.messages_per_chunk = n;
        self
    }

    /// A message of any type; `stamp_ns` is its record time (nanoseconds since the epoch).
    /// A topic keeps the type of its first message.
    pub fn message(mut self, topic: &str, msg_type: &str, stamp_ns: u64, payload: Vec<u8>) -> Self {
        let conn = match self.connections.iter().position(|c| c.topic == topic) {
            Some(i) => {
                assert_eq!(self.connections[i].msg_type, msg_type, "topic {topic} changes type");
                i
            }
            None => {
                self.connections.push(Connection { topic: topic.into(), msg_type: msg_type.into() });
                self.connections.len() - 1
            }
        };
        self.messages.push(Message { conn: conn as u32, stamp_ns, payload });
        self
    }

    /// A `sensor_msgs/PointCloud2`, recorded at its header stamp.
    pub fn cloud(self, topic: &str, cloud: &CloudMessage) -> Self {
        self.message(topic, ros_messages::CLOUD_TYPE, cloud.stamp_ns, cloud.to_ros())
    }

    /// A `geometry_msgs/PoseStamped`, recorded at its stamp.
    pub fn pose(self, topic: &str, frame_id: &str, stamp_ns: u64, position: [f64; 3], orientation: [f64; 4]) -> Self {
        let payload = ros_messages::pose_stamped(frame_id, stamp_ns, position, orientation);
        self.message(topic, ros_messages::POSE_TYPE, stamp_ns, payload)
    }

    /// Writes the bag to `path`.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        std::fs::write(path, self.finish())
    }

    /// The bag file's bytes.
    pub fn finish(&self) -> Vec<u8> {
        // The header's length does not depend on the values it holds.
        let header_len = 8 + self.bag_header(0, 0).len();
        let padding = if self.pad_header { BAG_HEADER_LEN - header_len } else { 0 };
        let first_chunk_pos = VERSION_LINE.len() + header_len + padding;
        let mut body = Vec::new();
        let mut chunk_infos = Vec::new();
        for messages in self.messages.chunks(self.messages_per_chunk.min(self.messages.len().max(1))) {
            let chunk_pos = (first_chunk_pos + body.len()) as u64;
            chunk_infos.push(self.write_chunk(&mut body, chunk_pos, messages));
        }
        let index_pos = (first_chunk_pos + body.len()) as u64;
        for conn in 0..self.connections.len() as u32 {
            self.write_connection(&mut body, conn);
        }
        for info in &chunk_infos {
            body.extend_from_slice(info);
        }

        let mut out = VERSION_LINE.to_vec();
        push_record(&mut out, &self.bag_header(index_pos, chunk_infos.len() as u32), &vec![b' '; padding]);
        assert_eq!(out.len(), first_chunk_pos);
        out.extend_from_slice(&body);
        out
    }

    fn bag_header(&self, index_pos: u64, chunk_count: u32) -> Vec<u8> {
        fields(&[
            ("op", vec![OP_BAG_HEADER]),
            ("index_pos", index_pos.to_le_bytes().to_vec()),
            ("conn_count", (self.connections.len() as u32).to_le_bytes().to_vec()),
            ("chunk_count", chunk_count.to_le_bytes().to_vec()),
        ])
    }

    /// Appends a chunk record and its index data records; returns the chunk's chunk info record.
    fn write_chunk(&self, out: &mut Vec<u8>, chunk_pos: u64, messages: &[Message]) -> Vec<u8> {
        let mut data = Vec::new();
        // Per connection in the chunk: (conn, [(time, offset in the chunk's data)]).
        let mut index: Vec<(u32, Vec<(u64, u32)>)> = Vec::new();
        for m in messages {
            let entries = match index.iter().position(|(conn, _)| *conn == m.conn) {
                Some(i) => &mut index[i].1,
                None => {
                    self.write_connection(&mut data, m.conn);
                    index.push((m.conn, Vec::new()));
                    &mut index.last_mut().expect("just pushed").1
                }
            };
            entries.push((m.stamp_ns, data.len() as u32));
            let header = fields(&[
                ("op", vec![OP_MESSAGE_DATA]),
                ("conn", m.conn.to_le_bytes().to_vec()),
                ("time", time(m.stamp_ns).to_vec()),
            ]);
            push_record(&mut data, &header, &m.payload);
        }
        let header = fields(&[
            ("op", vec![OP_CHUNK]),
            ("compression", b"none".to_vec()),
            ("size", (data.len() as u32).to_le_bytes().to_vec()),
        ]);
        push_record(out, &header, &data);

        for (conn, entries) in &index {
            let header = fields(&[
                ("op", vec![OP_INDEX_DATA]),
                ("ver", 1u32.to_le_bytes().to_vec()),
                ("conn", conn.to_le_bytes().to_vec()),
                ("count", (entries.len() as u32).to_le_bytes().to_vec()),
            ]);
            let data: Vec<u8> =
                entries.iter().flat_map(|&(t, offset)| [&time(t)[..], &offset.to_le_bytes()].concat()).collect();
            push_record(out, &header, &data);
        }

        let start = messages.iter().map(|m| m.stamp_ns).min().unwrap_or(0);
        let end = messages.iter().map(|m| m.stamp_ns).max().unwrap_or(0);
        let header = fields(&[
            ("op", vec![OP_CHUNK_INFO]),
            ("ver", 1u32.to_le_bytes().to_vec()),
            ("chunk_pos", chunk_pos.to_le_bytes().to_vec()),
            ("start_time", time(start).to_vec()),
            ("end_time", time(end).to_vec()),
            ("count", (index.len() as u32).to_le_bytes().to_vec()),
        ]);
        let counts: Vec<u8> = index
            .iter()
            .flat_map(|(conn, entries)| [conn.to_le_bytes(), (entries.len() as u32).to_le_bytes()].concat())
            .collect();
        let mut info = Vec::new();
        push_record(&mut info, &header, &counts);
        info
    }

    fn write_connection(&self, out: &mut Vec<u8>, conn: u32) {
        let c = &self.connections[conn as usize];
        let (md5sum, definition) = match c.msg_type.as_str() {
            ros_messages::CLOUD_TYPE => (ros_messages::CLOUD_MD5, ros_messages::CLOUD_DEFINITION),
            ros_messages::POSE_TYPE => (ros_messages::POSE_MD5, ros_messages::POSE_DEFINITION),
            // Readers check only that it is 32 hexadecimal digits.
            _ => ("00000000000000000000000000000000", ""),
        };
        let header = fields(&[
            ("op", vec![OP_CONNECTION]),
            ("conn", conn.to_le_bytes().to_vec()),
            ("topic", c.topic.clone().into_bytes()),
        ]);
        let data = fields(&[
            ("topic", c.topic.clone().into_bytes()),
            ("type", c.msg_type.clone().into_bytes()),
            ("md5sum", md5sum.as_bytes().to_vec()),
            ("message_definition", definition.as_bytes().to_vec()),
        ]);
        push_record(out, &header, &data);
    }
}

/// A record header: each field as `u32` length + `name=value`.
fn fields(list: &[(&str, Vec<u8>)]) -> Vec<u8> {
    let mut out = Vec::new();
    for (name, value) in list {
        out.extend_from_slice(&((name.len() + 1 + value.len()) as u32).to_le_bytes());
        out.extend_from_slice(name.as_bytes());
        out.push(b'=');
        out.extend_from_slice(value);
    }
    out
}

fn push_record(out: &mut Vec<u8>, header: &[u8], data: &[u8]) {
    out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    out.extend_from_slice(header);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
}

/// A ROS time: `u32` seconds, `u32` nanoseconds.
fn time(ns: u64) -> [u8; 8] {
    let mut out = [0; 8];
    out[..4].copy_from_slice(&((ns / 1_000_000_000) as u32).to_le_bytes());
    out[4..].copy_from_slice(&((ns % 1_000_000_000) as u32).to_le_bytes());
    out
}
