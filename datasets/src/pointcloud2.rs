//! `sensor_msgs/PointCloud2` without ROS: the message as plain data
//! ([`PointCloud2`], parsed from its ROS serialisation by [`parse_ros`]) and
//! the decoding of its points and channels ([`decode`]), shared by the bag
//! reader ([`crate::rosbag`]) and the live nodes.
//!
//! Decoding honours each field's offset, datatype and `count`, `point_step`,
//! `row_step` (padding at the end of points and rows) and `is_bigendian`, so
//! clouds with padded or extra fields (intensity, ring, time, ...) decode right.
//! What a cloud may carry besides `x y z`:
//! - `label`: the class id, any numeric type (floats are rounded);
//! - `prob_0`, `prob_1`, ...: per-class probabilities, reduced to their argmax
//!   as the label (the first largest wins) when there is no `label` field;
//! - `traversability`: a 0/1 measurement or a probability;
//! - any other field named in `scalar_fields` (a Gaussian layer's name, such
//!   as `friction`).
//!
//! A malformed cloud is an error naming what is wrong; nothing is guessed.

use std::collections::BTreeMap;

use mlmap_core::TRAVERSABILITY;
use thiserror::Error;

/// `sensor_msgs/PointField` datatypes.
pub struct PointField;

impl PointField {
    pub const INT8: u8 = 1;
    pub const UINT8: u8 = 2;
    pub const INT16: u8 = 3;
    pub const UINT16: u8 = 4;
    pub const INT32: u8 = 5;
    pub const UINT32: u8 = 6;
    pub const FLOAT32: u8 = 7;
    pub const FLOAT64: u8 = 8;
}

/// One field of a cloud's point layout.
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    pub name: String,
    pub offset: u32,
    pub datatype: u8,
    pub count: u32,
}

/// A `sensor_msgs/PointCloud2` message as plain data.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PointCloud2 {
    pub frame_id: String,
    /// Header stamp in nanoseconds.
    pub stamp_ns: i64,
    pub height: u32,
    pub width: u32,
    pub fields: Vec<Field>,
    pub is_bigendian: bool,
    pub point_step: u32,
    pub row_step: u32,
    pub data: Vec<u8>,
}

/// What decoding reads of a cloud: its layout and its bytes, borrowed (a live
/// node decodes its message in place, without copying the data).
#[derive(Clone, Copy, Debug)]
pub struct CloudView<'a> {
    pub height: u32,
    pub width: u32,
    pub fields: &'a [Field],
    pub is_bigendian: bool,
    pub point_step: u32,
    pub row_step: u32,
    pub data: &'a [u8],
}

impl PointCloud2 {
    pub fn view(&self) -> CloudView<'_> {
        CloudView {
            height: self.height,
            width: self.width,
            fields: &self.fields,
            is_bigendian: self.is_bigendian,
            point_step: self.point_step,
            row_step: self.row_step,
            data: &self.data,
        }
    }
}

#[derive(Debug, Error, PartialEq)]
pub enum CloudError {
    #[error("the cloud has no `{0}` field (fields: {1})")]
    MissingField(String, String),
    #[error("field `{name}` has datatype {datatype}, which is not a PointField type (1..8)")]
    BadDatatype { name: String, datatype: u8 },
    #[error("field `{name}` (offset {offset}, {size} bytes) does not fit in point_step {point_step}")]
    FieldOutsidePoint { name: String, offset: u32, size: u32, point_step: u32 },
    #[error("row_step {row_step} is smaller than width {width} × point_step {point_step}")]
    RowTooShort { row_step: u32, width: u32, point_step: u32 },
    #[error("data holds {got} bytes, but height {height} × row_step {row_step} needs {need}")]
    Truncated { got: usize, need: usize, height: u32, row_step: u32 },
    #[error("point_step is 0 for a cloud of {0} points")]
    ZeroStep(u64),
}

/// The points and per-point channels of one cloud, in the cloud's frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DecodedCloud {
    pub points: Vec<[f32; 3]>,
    pub labels: Option<Vec<u32>>,
    /// Float channels by name, [`TRAVERSABILITY`] among them.
    pub fields: BTreeMap<String, Vec<f32>>,
}

/// Reads one field of every point as f64.
struct FieldReader {
    offset: usize,
    datatype: u8,
}

fn datatype_size(datatype: u8) -> Option<u32> {
    match datatype {
        PointField::INT8 | PointField::UINT8 => Some(1),
        PointField::INT16 | PointField::UINT16 => Some(2),
        PointField::INT32 | PointField::UINT32 | PointField::FLOAT32 => Some(4),
        PointField::FLOAT64 => Some(8),
        _ => None,
    }
}

impl FieldReader {
    fn read(&self, point: &[u8], big_endian: bool) -> f64 {
        let b = &point[self.offset..];
        macro_rules! num {
            ($t:ty, $n:expr) => {{
                let bytes: [u8; $n] = b[..$n].try_into().expect("field inside point");
                (if big_endian { <$t>::from_be_bytes(bytes) } else { <$t>::from_le_bytes(bytes) }) as f64
            }};
        }
        match self.datatype {
            PointField::INT8 => b[0] as i8 as f64,
            PointField::UINT8 => b[0] as f64,
            PointField::INT16 => num!(i16, 2),
            PointField::UINT16 => num!(u16, 2),
            PointField::INT32 => num!(i32, 4),
            PointField::UINT32 => num!(u32, 4),
            PointField::FLOAT32 => num!(f32, 4),
            _ => num!(f64, 8),
        }
    }
}

/// Checks the cloud's layout; returns the readers of the named fields (None where absent).
fn readers(cloud: &CloudView, names: &[&str]) -> Result<Vec<Option<FieldReader>>, CloudError> {
    let points = cloud.width as u64 * cloud.height as u64;
    if cloud.point_step == 0 && points > 0 {
        return Err(CloudError::ZeroStep(points));
    }
    if (cloud.row_step as u64) < cloud.width as u64 * cloud.point_step as u64 {
        return Err(CloudError::RowTooShort {
            row_step: cloud.row_step,
            width: cloud.width,
            point_step: cloud.point_step,
        });
    }
    let need = cloud.height as usize * cloud.row_step as usize;
    if cloud.data.len() < need {
        return Err(CloudError::Truncated {
            got: cloud.data.len(),
            need,
            height: cloud.height,
            row_step: cloud.row_step,
        });
    }
    names
        .iter()
        .map(|name| {
            let Some(f) = cloud.fields.iter().find(|f| f.name == *name) else { return Ok(None) };
            let size = datatype_size(f.datatype)
                .ok_or_else(|| CloudError::BadDatatype { name: f.name.clone(), datatype: f.datatype })?;
            if f.offset as u64 + size as u64 > cloud.point_step as u64 {
                return Err(CloudError::FieldOutsidePoint {
                    name: f.name.clone(),
                    offset: f.offset,
                    size,
                    point_step: cloud.point_step,
                });
            }
            Ok(Some(FieldReader { offset: f.offset as usize, datatype: f.datatype }))
        })
        .collect()
}

fn field_names(cloud: &CloudView) -> String {
    cloud.fields.iter().map(|f| f.name.as_str()).collect::<Vec<_>>().join(" ")
}

/// Every point's bytes, row by row (skipping row padding).
fn point_bytes<'a>(cloud: &CloudView<'a>) -> impl Iterator<Item = &'a [u8]> {
    let (step, width) = (cloud.point_step as usize, cloud.width as usize);
    cloud
        .data
        .chunks(cloud.row_step.max(1) as usize)
        .take(cloud.height as usize)
        .flat_map(move |row| (0..width).map(move |i| &row[i * step..(i + 1) * step]))
}

/// Decodes `x y z` and the optional channels; `scalar_fields` are extra fields to keep.
pub fn decode(cloud: &CloudView, scalar_fields: &[String]) -> Result<DecodedCloud, CloudError> {
    let prob_names: Vec<String> =
        (0..).map(|k| format!("prob_{k}")).take_while(|n| cloud.fields.iter().any(|f| &f.name == n)).collect();
    let mut names: Vec<&str> = vec!["x", "y", "z", "label", TRAVERSABILITY];
    names.extend(prob_names.iter().map(String::as_str));
    names.extend(scalar_fields.iter().map(String::as_str));
    let mut r = readers(cloud, &names)?;
    for axis in 0..3 {
        if r[axis].is_none() {
            return Err(CloudError::MissingField(names[axis].to_string(), field_names(cloud)));
        }
    }
    let scalars: Vec<(String, FieldReader)> = r
        .drain(5 + prob_names.len()..)
        .zip(scalar_fields)
        .filter_map(|(reader, name)| reader.map(|rd| (name.clone(), rd)))
        .collect();
    let probs: Vec<FieldReader> = r.drain(5..).flatten().collect();
    let mut it = r.into_iter();
    let (x, y, z) = (it.next().flatten().unwrap(), it.next().flatten().unwrap(), it.next().flatten().unwrap());
    let (label, trav) = (it.next().flatten(), it.next().flatten());

    let big = cloud.is_bigendian;
    let n = cloud.width as usize * cloud.height as usize;
    let mut out = DecodedCloud { points: Vec::with_capacity(n), ..Default::default() };
    let mut labels = (label.is_some() || !probs.is_empty()).then(|| Vec::with_capacity(n));
    let mut travs = trav.as_ref().map(|_| Vec::with_capacity(n));
    let mut fields: Vec<Vec<f32>> = scalars.iter().map(|_| Vec::with_capacity(n)).collect();
    for p in point_bytes(cloud) {
        out.points.push([x.read(p, big) as f32, y.read(p, big) as f32, z.read(p, big) as f32]);
        if let Some(l) = labels.as_mut() {
            l.push(match &label {
                Some(rd) => label_value(rd.read(p, big)),
                None => argmax(probs.iter().map(|rd| rd.read(p, big))),
            });
        }
        if let (Some(t), Some(rd)) = (travs.as_mut(), &trav) {
            t.push(rd.read(p, big) as f32);
        }
        for (values, (_, rd)) in fields.iter_mut().zip(&scalars) {
            values.push(rd.read(p, big) as f32);
        }
    }
    out.labels = labels;
    out.fields = scalars.into_iter().map(|(name, _)| name).zip(fields).collect();
    if let Some(t) = travs {
        out.fields.insert(TRAVERSABILITY.to_string(), t);
    }
    Ok(out)
}

/// A label value as a class id; negative or non-finite values become `u32::MAX`,
/// which the map rejects as out of range (with the cloud's name in the error).
fn label_value(v: f64) -> u32 {
    if v.is_finite() && v >= 0.0 && v <= u32::MAX as f64 {
        v.round() as u32
    } else {
        u32::MAX
    }
}

fn argmax(values: impl Iterator<Item = f64>) -> u32 {
    let mut best = (0u32, f64::NEG_INFINITY);
    for (k, v) in values.enumerate() {
        if v > best.1 {
            best = (k as u32, v);
        }
    }
    best.0
}

/// Reads ROS-serialised little-endian primitives.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let end =
            end.ok_or_else(|| format!("the message ends inside {what} (byte {} of {})", self.at, self.bytes.len()))?;
        let out = &self.bytes[self.at..end];
        self.at = end;
        Ok(out)
    }
    fn u8(&mut self, what: &str) -> Result<u8, String> {
        Ok(self.take(1, what)?[0])
    }
    fn u32(&mut self, what: &str) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take(4, what)?.try_into().unwrap()))
    }
    fn f64(&mut self, what: &str) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.take(8, what)?.try_into().unwrap()))
    }
    fn string(&mut self, what: &str) -> Result<String, String> {
        let n = self.u32(what)? as usize;
        String::from_utf8(self.take(n, what)?.to_vec()).map_err(|_| format!("{what} is not UTF-8"))
    }
    /// `std_msgs/Header`: (frame_id, stamp in ns).
    fn header(&mut self) -> Result<(String, i64), String> {
        self.u32("header.seq")?;
        let sec = self.u32("header.stamp")? as i64;
        let nsec = self.u32("header.stamp")? as i64;
        Ok((self.string("header.frame_id")?, sec * 1_000_000_000 + nsec))
    }
}

/// Parses a ROS-serialised `sensor_msgs/PointCloud2` (a bag record's payload).
pub fn parse_ros(bytes: &[u8]) -> Result<PointCloud2, String> {
    let mut r = Reader { bytes, at: 0 };
    let (frame_id, stamp_ns) = r.header()?;
    let (height, width) = (r.u32("height")?, r.u32("width")?);
    let n = r.u32("fields")? as usize;
    let mut fields = Vec::with_capacity(n.min(64));
    for _ in 0..n {
        let name = r.string("field name")?;
        let offset = r.u32("field offset")?;
        let datatype = r.u8("field datatype")?;
        fields.push(Field { name, offset, datatype, count: r.u32("field count")? });
    }
    let is_bigendian = r.u8("is_bigendian")? != 0;
    let (point_step, row_step) = (r.u32("point_step")?, r.u32("row_step")?);
    let len = r.u32("data")? as usize;
    let data = r.take(len, "data")?.to_vec();
    Ok(PointCloud2 { frame_id, stamp_ns, height, width, fields, is_bigendian, point_step, row_step, data })
}

/// A `geometry_msgs/PoseStamped` as (frame_id, stamp ns, position, orientation x y z w).
pub type Pose = (String, i64, [f64; 3], [f64; 4]);

/// Parses a ROS-serialised `geometry_msgs/PoseStamped`.
pub fn parse_ros_pose(bytes: &[u8]) -> Result<Pose, String> {
    let mut r = Reader { bytes, at: 0 };
    let (frame_id, stamp) = r.header()?;
    let p = [r.f64("position")?, r.f64("position")?, r.f64("position")?];
    let q = [r.f64("orientation")?, r.f64("orientation")?, r.f64("orientation")?, r.f64("orientation")?];
    Ok((frame_id, stamp, p, q))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(name: &str, offset: u32, datatype: u8) -> Field {
        Field { name: name.into(), offset, datatype, count: 1 }
    }

    /// Two points with a padded layout: x y z f32, a u16 label at 14, 4 bytes padding; row padding 3.
    fn padded(big_endian: bool) -> PointCloud2 {
        let mut data = Vec::new();
        for (p, label) in [([1.0f32, 2.0, 3.0], 7u16), ([-4.0, 5.5, 0.25], 300)] {
            for v in p {
                data.extend_from_slice(&if big_endian { v.to_be_bytes() } else { v.to_le_bytes() });
            }
            data.extend_from_slice(&[0, 0]);
            data.extend_from_slice(&if big_endian { label.to_be_bytes() } else { label.to_le_bytes() });
            data.extend_from_slice(&[9; 4]);
        }
        data.extend_from_slice(&[0; 3]);
        PointCloud2 {
            height: 1,
            width: 2,
            fields: vec![
                field("x", 0, PointField::FLOAT32),
                field("y", 4, PointField::FLOAT32),
                field("z", 8, PointField::FLOAT32),
                field("label", 14, PointField::UINT16),
            ],
            is_bigendian: big_endian,
            point_step: 20,
            row_step: 43,
            data,
            ..Default::default()
        }
    }

    #[test]
    fn offsets_padding_and_endianness() {
        for big in [false, true] {
            let d = decode(&padded(big).view(), &[]).unwrap();
            assert_eq!(d.points, vec![[1.0, 2.0, 3.0], [-4.0, 5.5, 0.25]]);
            assert_eq!(d.labels, Some(vec![7, 300]));
            assert_eq!(d.fields.get(TRAVERSABILITY), None);
        }
    }

    #[test]
    fn malformed_clouds_are_named_errors() {
        let mut c = padded(false);
        c.data.truncate(30);
        assert!(matches!(decode(&c.view(), &[]), Err(CloudError::Truncated { got: 30, need: 43, .. })));
        let mut c = padded(false);
        c.point_step = 12;
        c.row_step = 24;
        assert!(matches!(decode(&c.view(), &[]), Err(CloudError::FieldOutsidePoint { .. })));
        let mut c = padded(false);
        c.row_step = 10;
        assert!(matches!(decode(&c.view(), &[]), Err(CloudError::RowTooShort { .. })));
        let mut c = padded(false);
        c.fields.remove(2);
        assert_eq!(decode(&c.view(), &[]), Err(CloudError::MissingField("z".into(), "x y label".into())));
        let mut c = padded(false);
        c.fields[3].datatype = 0;
        assert!(matches!(decode(&c.view(), &[]), Err(CloudError::BadDatatype { .. })));
    }

    #[test]
    fn truncated_messages_are_errors() {
        let e = parse_ros(&[0; 10]).unwrap_err();
        assert!(e.contains("ends inside header.stamp"), "{e}");
        assert!(parse_ros_pose(&[0; 20]).is_err());
    }

    #[test]
    fn negative_labels_are_out_of_range() {
        assert_eq!(label_value(-1.0), u32::MAX);
        assert_eq!(label_value(f64::NAN), u32::MAX);
        assert_eq!(label_value(3.4), 3);
    }
}
