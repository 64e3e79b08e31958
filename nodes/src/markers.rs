//! Map layers as RViz markers: `visualization_msgs/MarkerArray`s of CUBE_LIST
//! markers in namespace `map`, one marker per tile of the map (a cube of
//! [`TILE_BLOCKS`]³ blocks), cubes of the map's resolution.
//!
//! The original sent the whole map as one array after every scan, which costs
//! time in proportion to the map. Here a message carries only the tiles that
//! changed (an emptied tile is a DELETE); RViz keeps the others, since it
//! keeps markers by namespace and id. A subscriber that wants the whole map
//! adds the arrays up ([`Scene`]); a new subscriber is sent every tile.

use std::collections::BTreeMap;

use crate::msg::geometry_msgs::Point;
use crate::msg::std_msgs::ColorRGBA;
use crate::msg::visualization_msgs::{Marker, MarkerArray};

/// Cell centres with colours, ready for a marker.
pub type Cubes = Vec<([f64; 3], [f32; 4])>;

/// Blocks per tile edge: a tile is small enough that a scan redraws few
/// cells outside what it changed, large enough that RViz handles the markers.
pub const TILE_BLOCKS: i32 = 4;

/// The marker namespace of map cubes.
pub const NAMESPACE: &str = "map";

/// One tile's marker: its cubes (ADD), or a DELETE when it has none (RViz
/// reports an empty CUBE_LIST as an error).
pub fn tile_marker(
    id: i32,
    cubes: &[([f64; 3], [f32; 4])],
    resolution: f64,
    frame: &str,
    stamp: rosrust::Time,
) -> Marker {
    let mut m = Marker { ns: NAMESPACE.into(), id, type_: Marker::CUBE_LIST as i32, ..Default::default() };
    m.header.frame_id = frame.to_string();
    m.header.stamp = stamp;
    m.action = if cubes.is_empty() { Marker::DELETE as i32 } else { Marker::ADD as i32 };
    m.pose.orientation.w = 1.0;
    (m.scale.x, m.scale.y, m.scale.z) = (resolution, resolution, resolution);
    m.color = ColorRGBA { r: 0.0, g: 0.0, b: 1.0, a: 1.0 };
    m.points = cubes.iter().map(|(p, _)| Point { x: p[0], y: p[1], z: p[2] }).collect();
    m.colors = cubes.iter().map(|(_, c)| ColorRGBA { r: c[0], g: c[1], b: c[2], a: c[3] }).collect();
    m
}

/// All of `cubes` as one array of a single marker (id 0), for a whole map at once.
pub fn marker_array(cubes: &Cubes, resolution: f64, frame: &str, stamp: rosrust::Time) -> MarkerArray {
    MarkerArray { markers: vec![tile_marker(0, cubes, resolution, frame, stamp)] }
}

/// Cubes in one array (what one message carries).
pub fn cube_count(array: &MarkerArray) -> usize {
    array.markers.iter().map(|m| m.points.len()).sum()
}

/// What a display shows after a sequence of marker arrays: markers by
/// namespace and id, ADD replacing, DELETE removing, DELETEALL clearing.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    markers: BTreeMap<(String, i32), Marker>,
}

impl Scene {
    pub fn apply(&mut self, array: &MarkerArray) {
        for m in &array.markers {
            let key = (m.ns.clone(), m.id);
            match m.action as u8 {
                Marker::ADD => {
                    self.markers.insert(key, m.clone());
                }
                Marker::DELETE => {
                    self.markers.remove(&key);
                }
                Marker::DELETEALL => self.markers.clear(),
                _ => {}
            }
        }
    }

    pub fn markers(&self) -> impl Iterator<Item = &Marker> {
        self.markers.values()
    }

    /// Cubes shown.
    pub fn cube_count(&self) -> usize {
        self.markers.values().map(|m| m.points.len()).sum()
    }

    /// Cubes shown with their colours, sorted by position.
    pub fn cubes(&self) -> Vec<([f64; 3], [f32; 4])> {
        let mut out: Vec<([f64; 3], [f32; 4])> = self
            .markers
            .values()
            .flat_map(|m| m.points.iter().zip(&m.colors).map(|(p, c)| ([p.x, p.y, p.z], [c.r, c.g, c.b, c.a])))
            .collect();
        out.sort_by(|a, b| a.0.partial_cmp(&b.0).expect("finite centres"));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_add_replace_and_delete_in_a_scene() {
        let a = vec![([0.15, 0.15, 0.15], [1.0, 0.0, 0.0, 1.0]), ([0.45, 0.15, 0.15], [0.0, 1.0, 0.0, 1.0])];
        let m = tile_marker(7, &a, 0.3, "odom", rosrust::Time { sec: 5, nsec: 0 });
        assert_eq!((m.ns.as_str(), m.id, m.scale.x, m.header.frame_id.as_str()), ("map", 7, 0.3, "odom"));
        assert_eq!((m.action, m.type_), (Marker::ADD as i32, Marker::CUBE_LIST as i32));
        let mut scene = Scene::default();
        scene.apply(&MarkerArray { markers: vec![m, tile_marker(8, &a[..1], 0.3, "odom", Default::default())] });
        assert_eq!(scene.cube_count(), 3);
        // A tile redrawn replaces its cubes; an emptied tile is deleted.
        let update = MarkerArray {
            markers: vec![
                tile_marker(7, &a[1..], 0.3, "odom", Default::default()),
                tile_marker(8, &[], 0.3, "odom", Default::default()),
            ],
        };
        assert_eq!(update.markers[1].action, Marker::DELETE as i32);
        scene.apply(&update);
        assert_eq!(scene.cube_count(), 1);
        assert_eq!(scene.cubes()[0].1, [0.0, 1.0, 0.0, 1.0]);
    }
}
