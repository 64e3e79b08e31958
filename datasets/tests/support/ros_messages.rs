//! ROS 1 serialisation of the two messages the bag reader uses,
//! `sensor_msgs/PointCloud2` and `geometry_msgs/PoseStamped`, written by hand
//! (little endian; a string is a `u32` length and its bytes; an array a `u32`
//! count and its items).

/// `sensor_msgs/PointField` datatypes.
pub const UINT16: u8 = 4;
pub const UINT32: u8 = 6;
pub const FLOAT32: u8 = 7;
pub const FLOAT64: u8 = 8;

/// Registered md5sums and short definitions, as a recorder writes them into a bag's connections.
pub const CLOUD_TYPE: &str = "sensor_msgs/PointCloud2";
pub const CLOUD_MD5: &str = "1158d486dd51d683ce2f1be655c3c181";
pub const CLOUD_DEFINITION: &str = "std_msgs/Header header\nuint32 height\nuint32 width\nPointField[] fields\n\
    bool is_bigendian\nuint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense\n";
pub const POSE_TYPE: &str = "geometry_msgs/PoseStamped";
pub const POSE_MD5: &str = "d3812c3cbc69362b77dc0b19b345f8f5";
pub const POSE_DEFINITION: &str = "std_msgs/Header header\ngeometry_msgs/Pose pose\n";

/// One `sensor_msgs/PointField`.
#[derive(Clone, Debug)]
pub struct PointField {
    pub name: String,
    pub offset: u32,
    pub datatype: u8,
    pub count: u32,
}

/// A `sensor_msgs/PointCloud2` message, every field as it is serialised.
#[derive(Clone, Debug)]
pub struct CloudMessage {
    pub seq: u32,
    pub frame_id: String,
    pub stamp_ns: u64,
    pub height: u32,
    pub width: u32,
    pub fields: Vec<PointField>,
    pub is_bigendian: bool,
    pub point_step: u32,
    pub row_step: u32,
    pub data: Vec<u8>,
    pub is_dense: bool,
}

impl CloudMessage {
    /// An unorganised cloud (`height` 1) of `x y z` float32 and a uint32 `label` per point.
    pub fn xyz_label(frame_id: &str, stamp_ns: u64, points: &[[f32; 3]], labels: &[u32]) -> CloudMessage {
        assert_eq!(points.len(), labels.len(), "one label per point");
        let field = |name: &str, offset, datatype| PointField { name: name.into(), offset, datatype, count: 1 };
        let mut data = Vec::with_capacity(16 * points.len());
        for (point, label) in points.iter().zip(labels) {
            point.iter().for_each(|v| data.extend_from_slice(&v.to_le_bytes()));
            data.extend_from_slice(&label.to_le_bytes());
        }
        CloudMessage {
            seq: 0,
            frame_id: frame_id.into(),
            stamp_ns,
            height: 1,
            width: points.len() as u32,
            fields: vec![
                field("x", 0, FLOAT32),
                field("y", 4, FLOAT32),
                field("z", 8, FLOAT32),
                field("label", 12, UINT32),
            ],
            is_bigendian: false,
            point_step: 16,
            row_step: 16 * points.len() as u32,
            data,
            is_dense: true,
        }
    }

    /// The message's ROS serialisation: a bag record's payload.
    pub fn to_ros(&self) -> Vec<u8> {
        let mut out = header(self.seq, self.stamp_ns, &self.frame_id);
        push_u32(&mut out, self.height);
        push_u32(&mut out, self.width);
        push_u32(&mut out, self.fields.len() as u32);
        for f in &self.fields {
            push_string(&mut out, &f.name);
            push_u32(&mut out, f.offset);
            out.push(f.datatype);
            push_u32(&mut out, f.count);
        }
        out.push(self.is_bigendian as u8);
        push_u32(&mut out, self.point_step);
        push_u32(&mut out, self.row_step);
        push_u32(&mut out, self.data.len() as u32);
        out.extend_from_slice(&self.data);
        out.push(self.is_dense as u8);
        out
    }
}

/// A serialised `geometry_msgs/PoseStamped`: `position` x y z, `orientation` x y z w.
pub fn pose_stamped(frame_id: &str, stamp_ns: u64, position: [f64; 3], orientation: [f64; 4]) -> Vec<u8> {
    let mut out = header(0, stamp_ns, frame_id);
    for v in position.iter().chain(&orientation) {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// `std_msgs/Header`: seq, stamp (u32 seconds, u32 nanoseconds), frame_id.
fn header(seq: u32, stamp_ns: u64, frame_id: &str) -> Vec<u8> {
    let mut out = Vec::new();
    push_u32(&mut out, seq);
    push_u32(&mut out, (stamp_ns / 1_000_000_000) as u32);
    push_u32(&mut out, (stamp_ns % 1_000_000_000) as u32);
    push_string(&mut out, frame_id);
    out
}

fn push_u32(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn push_string(out: &mut Vec<u8>, s: &str) {
    push_u32(out, s.len() as u32);
    out.extend_from_slice(s.as_bytes());
}
