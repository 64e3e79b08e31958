//! One sensor sweep as the readers deliver it, before any preparation.

use std::collections::BTreeMap;

use crate::transform::Transform;

/// A scan: points in the sensor (or any) frame, the transform into the map
/// frame, the sensor origin in the map frame, and optional per-point channels.
///
/// Channels are parallel to `points`. A `NaN` in a float channel means "no
/// measurement at this point" for that channel.
#[derive(Clone, Debug, Default)]
pub struct Scan {
    /// Points in the scan's own frame.
    pub points: Vec<[f32; 3]>,
    /// Scan frame → map frame.
    pub to_map: Transform,
    /// Sensor origin in the map frame.
    pub origin: [f64; 3],
    /// Semantic class id per point (class 0 is reserved for "free").
    pub labels: Option<Vec<u32>>,
    /// Named float channels per point: [`TRAVERSABILITY`], friction,
    /// temperature, ... All are downsampled alike (mean of the finite values).
    pub fields: BTreeMap<String, Vec<f32>>,
}

/// The channel of per-point traversability measurements: 0 or 1, or a
/// probability in [0, 1] (a network's output).
pub const TRAVERSABILITY: &str = "traversability";

impl Scan {
    /// A scan whose points are already in the map frame.
    pub fn in_map_frame(points: Vec<[f32; 3]>, origin: [f64; 3]) -> Self {
        Scan { points, origin, ..Default::default() }
    }

    /// A scan in the sensor frame; the origin is the translation of `to_map`.
    pub fn in_sensor_frame(points: Vec<[f32; 3]>, to_map: Transform) -> Self {
        Scan { points, origin: to_map.translation(), to_map, ..Default::default() }
    }

    /// The float channel `name`, if the scan has it.
    pub fn field(&self, name: &str) -> Option<&Vec<f32>> {
        self.fields.get(name)
    }

    /// Sets the float channel `name`; `None` removes it.
    pub fn set_field(&mut self, name: &str, values: Option<Vec<f32>>) {
        match values {
            Some(v) => self.fields.insert(name.to_string(), v),
            None => self.fields.remove(name),
        };
    }

    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Points in the map frame (double-precision transform, rounded to `f32`).
    pub fn map_points(&self) -> Vec<[f32; 3]> {
        if self.to_map.is_identity() {
            return self.points.clone();
        }
        self.points.iter().map(|&p| self.to_map.apply_f32(p)).collect()
    }
}
