//! `sensor_msgs/PointCloud2` ↔ mlmap scans. Decoding is
//! [`mlmap_datasets::pointcloud2`] (shared with the bag reader); this module
//! converts rosrust's message to it and encodes clouds for `mlmap play`.

use mlmap_datasets::pointcloud2::{self as plain, CloudView, Field};
pub use mlmap_datasets::pointcloud2::{CloudError, DecodedCloud};

use crate::msg::sensor_msgs::{PointCloud2, PointField};

/// The fields of rosrust's message as the decoder's.
fn fields(cloud: &PointCloud2) -> Vec<Field> {
    let field = |f: &PointField| Field { name: f.name.clone(), offset: f.offset, datatype: f.datatype, count: f.count };
    cloud.fields.iter().map(field).collect()
}

/// Decodes `x y z` and the optional channels; `scalar_fields` are extra fields to keep.
/// The message's data is read in place.
pub fn decode(cloud: &PointCloud2, scalar_fields: &[String]) -> Result<DecodedCloud, CloudError> {
    let fields = fields(cloud);
    let view = CloudView {
        height: cloud.height,
        width: cloud.width,
        fields: &fields,
        is_bigendian: cloud.is_bigendian,
        point_step: cloud.point_step,
        row_step: cloud.row_step,
        data: &cloud.data,
    };
    plain::decode(&view, scalar_fields)
}

/// A dense little-endian cloud with `x y z` as FLOAT32 and the given extra
/// FLOAT32 channels (used by `mlmap play` and the tests).
pub fn encode(frame_id: &str, stamp: rosrust::Time, points: &[[f32; 3]], channels: &[(&str, &[f32])]) -> PointCloud2 {
    let names: Vec<&str> = ["x", "y", "z"].into_iter().chain(channels.iter().map(|(n, _)| *n)).collect();
    let fields: Vec<PointField> = names
        .iter()
        .enumerate()
        .map(|(i, n)| PointField { name: n.to_string(), offset: 4 * i as u32, datatype: PointField::FLOAT32, count: 1 })
        .collect();
    let step = 4 * names.len();
    let mut data = Vec::with_capacity(step * points.len());
    for (i, p) in points.iter().enumerate() {
        for v in p {
            data.extend_from_slice(&v.to_le_bytes());
        }
        for (_, values) in channels {
            data.extend_from_slice(&values[i].to_le_bytes());
        }
    }
    let mut cloud = PointCloud2 {
        height: 1,
        width: points.len() as u32,
        fields,
        is_bigendian: false,
        point_step: step as u32,
        row_step: (step * points.len()) as u32,
        data,
        is_dense: false,
        ..Default::default()
    };
    cloud.header.frame_id = frame_id.to_string();
    cloud.header.stamp = stamp;
    cloud
}

#[cfg(test)]
mod tests {
    use super::*;
    use rosrust::RosMsg;

    #[test]
    fn encoded_clouds_round_trip_through_ros_serialisation() {
        let pts = [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]];
        let c = encode(
            "map",
            rosrust::Time { sec: 3, nsec: 7 },
            &pts,
            &[("prob_0", &[0.1, 0.5]), ("prob_1", &[0.7, 0.2]), ("prob_2", &[0.2, 0.3]), ("friction", &[0.4, 0.9])],
        );
        let d = decode(&c, &["friction".to_string()]).unwrap();
        assert_eq!(d.points, pts.to_vec());
        assert_eq!(d.labels, Some(vec![1, 0]));
        assert_eq!(d.fields["friction"], vec![0.4, 0.9]);
        // The plain parser reads rosrust's serialisation, as a bag stores it (without
        // the length prefix of the wire format).
        let bytes = c.encode_vec().unwrap();
        let parsed = plain::parse_ros(&bytes[4..]).unwrap();
        assert_eq!((parsed.frame_id.as_str(), parsed.stamp_ns), ("map", 3_000_000_007));
        assert_eq!((parsed.fields, parsed.data), (fields(&c), c.data.clone()));
        assert_eq!(
            (parsed.height, parsed.width, parsed.is_bigendian, parsed.point_step, parsed.row_step),
            (c.height, c.width, c.is_bigendian, c.point_step, c.row_step)
        );
    }
}
