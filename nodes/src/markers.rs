//! Map layers as RViz markers, in the original's convention: one
//! `visualization_msgs/MarkerArray` per map, ten CUBE_LIST markers in namespace
//! `map` with ids 0..9, marker `i` drawing cubes of `resolution · 2^i`.
//!
//! mlmap never merges cells, so every cube is in marker 0, whose size is the
//! map's real resolution (the original hard-coded 0.1 m and drew cubes at the
//! wrong size at other resolutions); the empty levels go out as DELETE, which
//! RViz accepts where it reports an empty ADD as an error. Which cells and colours:
//! - semantic (layers of classes): OCCUPIED cells in their class's label-set colour;
//! - traversability (probability layers): cells with
//!   evidence, green if P(traversable) > 0.5 else red — only where the map's
//!   first layer of classes (if any) is OCCUPIED, as the original;
//! - variance maps: the same cells, jet colours of the variance over
//!   `[0, largest variance seen this session]`;
//! - scalar fields (Gaussian layers): known cells, jet colours of the mean over its current range;
//! - occupancy: OCCUPIED cells coloured by height (hue wheel over
//!   `[min_z, max_z]`, the map's extent when they are equal) and FREE cells grey.

use mlmap_core::{categorical_argmax, CellIndex, CellState, CellValue, Layer, Map, Posterior};
use mlmap_io::export::{known_cells, Palette};
use mlmap_io::render::jet;

use crate::msg::geometry_msgs::Point;
use crate::msg::std_msgs::ColorRGBA;
use crate::msg::visualization_msgs::{Marker, MarkerArray};

/// Number of markers in an array (octree levels of the original).
pub const LEVELS: usize = 10;

/// Cell centres with colours, ready for a marker array.
pub type Cubes = Vec<([f64; 3], [f32; 4])>;

/// Builds the ten-level marker array of `cubes`.
pub fn marker_array(cubes: &Cubes, resolution: f64, frame: &str, stamp: rosrust::Time) -> MarkerArray {
    let markers = (0..LEVELS)
        .map(|level| {
            let mut m =
                Marker { ns: "map".into(), id: level as i32, type_: Marker::CUBE_LIST as i32, ..Default::default() };
            m.header.frame_id = frame.to_string();
            if level == 0 {
                m.header.stamp = stamp;
            }
            // RViz flags an empty CUBE_LIST as an error; an empty level deletes its marker instead.
            let empty = level != 0 || cubes.is_empty();
            m.action = if empty { Marker::DELETE as i32 } else { Marker::ADD as i32 };
            m.pose.orientation.w = 1.0;
            let size = resolution * f64::powi(2.0, level as i32);
            (m.scale.x, m.scale.y, m.scale.z) = (size, size, size);
            m.color = ColorRGBA { r: 0.0, g: 0.0, b: 1.0, a: 1.0 };
            m.frame_locked = false;
            if level == 0 {
                m.points = cubes.iter().map(|(p, _)| Point { x: p[0], y: p[1], z: p[2] }).collect();
                m.colors = cubes.iter().map(|(_, c)| ColorRGBA { r: c[0], g: c[1], b: c[2], a: c[3] }).collect();
            }
            m
        })
        .collect();
    MarkerArray { markers }
}

/// Cubes counted over all levels of an array (what a subscriber sees).
pub fn cube_count(array: &MarkerArray) -> usize {
    array.markers.iter().map(|m| m.points.len()).sum()
}

fn rgb(c: [u8; 3]) -> [f32; 4] {
    [c[0] as f32 / 255.0, c[1] as f32 / 255.0, c[2] as f32 / 255.0, 1.0]
}

fn centres(map: &Map, cells: impl Iterator<Item = (CellIndex, [f32; 4])>) -> Cubes {
    let geo = map.geometry();
    cells.map(|(c, colour)| (geo.cell_center(c), colour)).collect()
}

/// OCCUPIED cells of a semantic layer in their class colours, in cell order.
/// Only each cell's state and most probable class are computed (not its full
/// value): this runs over the whole map at every marker refresh.
pub fn semantic_cubes(map: &Map, layer: &dyn Layer, palette: &Palette) -> Cubes {
    let (_, grid) = map.layer(layer.name()).expect("layer of this map");
    let geo = map.geometry();
    let mut cells: Vec<(CellIndex, u32)> = Vec::new();
    for (key, block) in grid.iter() {
        for (i, stats) in block.cells().enumerate() {
            if layer.state(Some(&stats)) != CellState::Occupied {
                continue;
            }
            let class = match layer.posterior(&stats) {
                Posterior::Categorical { evidence, prior } => categorical_argmax(evidence, prior) as u32,
                _ => 0,
            };
            cells.push((geo.cell_in_block(key.coord(), i), class));
        }
    }
    cells.sort_unstable_by_key(|(c, _)| *c);
    centres(map, cells.into_iter().map(|(c, class)| (c, rgb(palette.color(class)))))
}

/// Cells a Beta (traversability-like) or Gaussian layer draws, with their
/// values, in cell order: known cells that the map's semantic layer (if any)
/// calls OCCUPIED. The semantic block is looked up once per block, not per cell.
fn drawn_cells(map: &Map, layer: &dyn Layer) -> Vec<(CellIndex, CellValue)> {
    let (_, grid) = map.layer(layer.name()).expect("layer of this map");
    let semantic = map.layers().find(|(l, _)| l.cell_kind().is_categorical());
    let geo = map.geometry();
    let mut cells = Vec::new();
    for (key, block) in grid.iter() {
        let surface = semantic.map(|(l, g)| (l, g.block(key)));
        for (i, stats) in block.cells().enumerate() {
            if layer.state(Some(&stats)) == CellState::Unknown {
                continue;
            }
            if let Some((l, b)) = surface {
                if l.state(b.map(|b| b.cell(i)).as_deref()) != CellState::Occupied {
                    continue;
                }
            }
            cells.push((geo.cell_in_block(key.coord(), i), layer.value(Some(&stats))));
        }
    }
    cells.sort_unstable_by_key(|(c, _)| *c);
    cells
}

/// Green where P > 0.5, red elsewhere.
pub fn binary_cubes(map: &Map, layer: &dyn Layer) -> Cubes {
    let cells = drawn_cells(map, layer);
    centres(
        map,
        cells.into_iter().map(|(c, v)| {
            let green = v.p.unwrap_or(0.0) > 0.5;
            (c, if green { [0.0, 1.0, 0.0, 1.0] } else { [1.0, 0.0, 0.0, 1.0] })
        }),
    )
}

/// Jet colours of the posterior mean of a Gaussian layer over its current range.
pub fn field_cubes(map: &Map, layer: &dyn Layer) -> Cubes {
    let cells = drawn_cells(map, layer);
    let means: Vec<f32> = cells.iter().filter_map(|(_, v)| v.p).collect();
    let lo = means.iter().copied().fold(f32::INFINITY, f32::min) as f64;
    let hi = means.iter().copied().fold(f32::NEG_INFINITY, f32::max) as f64;
    let span = if hi > lo { hi - lo } else { 1.0 };
    centres(map, cells.into_iter().map(|(c, v)| (c, rgb(jet((v.p.unwrap_or(0.0) as f64 - lo) / span)))))
}

/// Jet colours of the variance over `[0, max_seen]`; raises `max_seen` to this map's largest.
pub fn variance_cubes(map: &Map, layer: &dyn Layer, max_seen: &mut f32) -> Cubes {
    let cells: Vec<(CellIndex, CellValue)> = if layer.cell_kind().is_categorical() {
        let (_, grid) = map.layer(layer.name()).expect("layer of this map");
        known_cells(map, layer, grid).into_iter().filter(|(_, v)| v.state == CellState::Occupied).collect()
    } else {
        drawn_cells(map, layer)
    };
    for (_, v) in &cells {
        *max_seen = max_seen.max(v.variance.unwrap_or(0.0));
    }
    let hi = if *max_seen > 0.0 { *max_seen as f64 } else { 1.0 };
    centres(map, cells.into_iter().map(|(c, v)| (c, rgb(jet(v.variance.unwrap_or(0.0) as f64 / hi)))))
}

/// LA3DM's colours: occupied cells by height, free cells grey. Returns (occupied, free).
pub fn occupancy_cubes(map: &Map, layer: &dyn Layer, min_z: f64, max_z: f64) -> (Cubes, Cubes) {
    let (_, grid) = map.layer(layer.name()).expect("layer of this map");
    let cells = known_cells(map, layer, grid);
    let geo = map.geometry();
    let (lo, hi) = if min_z < max_z {
        (min_z, max_z)
    } else {
        let zs = cells.iter().filter(|(_, v)| v.state == CellState::Occupied).map(|(c, _)| geo.cell_center(*c)[2]);
        zs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), z| (a.min(z), b.max(z)))
    };
    let mut occupied = Cubes::new();
    let mut free = Cubes::new();
    for (c, v) in cells {
        let p = geo.cell_center(c);
        match v.state {
            CellState::Occupied => {
                let t = if hi > lo { ((p[2] - lo) / (hi - lo)).clamp(0.0, 1.0) } else { 0.0 };
                occupied.push((p, hue((1.0 - t) * 0.8)));
            }
            CellState::Free => free.push((p, [0.8, 0.8, 0.8, 1.0])),
            _ => {}
        }
    }
    (occupied, free)
}

/// A fully saturated colour of hue `h` in [0, 1].
fn hue(h: f64) -> [f32; 4] {
    let h6 = (h.rem_euclid(1.0)) * 6.0;
    let f = (h6 - h6.floor()) as f32;
    let (r, g, b) = match h6 as u32 {
        0 => (1.0, f, 0.0),
        1 => (1.0 - f, 1.0, 0.0),
        2 => (0.0, 1.0, f),
        3 => (0.0, 1.0 - f, 1.0),
        4 => (f, 0.0, 1.0),
        _ => (1.0, 0.0, 1.0 - f),
    };
    [r, g, b, 1.0]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ten_levels_real_resolution_cubes_in_level_zero() {
        let cubes = vec![([0.15, 0.15, 0.15], [1.0, 0.0, 0.0, 1.0]), ([0.45, 0.15, 0.15], [0.0, 1.0, 0.0, 1.0])];
        let a = marker_array(&cubes, 0.3, "odom", rosrust::Time { sec: 5, nsec: 0 });
        assert_eq!(a.markers.len(), LEVELS);
        assert_eq!(a.markers[0].scale.x, 0.3);
        assert_eq!(a.markers[3].scale.x, 2.4);
        assert!(a
            .markers
            .iter()
            .all(|m| m.ns == "map" && m.type_ == Marker::CUBE_LIST as i32 && m.header.frame_id == "odom"));
        assert_eq!(a.markers[0].header.stamp.sec, 5);
        assert_eq!(a.markers[1].header.stamp.sec, 0);
        assert_eq!(cube_count(&a), 2);
        assert_eq!(a.markers[0].colors[1].g, 1.0);
        assert_eq!(a.markers[0].action, Marker::ADD as i32);
        assert!(a.markers[1..].iter().all(|m| m.action == Marker::DELETE as i32));
    }

    #[test]
    fn hue_wheel() {
        assert_eq!(hue(0.0), [1.0, 0.0, 0.0, 1.0]);
        assert_eq!(hue(1.0 / 3.0)[1], 1.0);
        assert_eq!(hue(2.0 / 3.0)[2], 1.0);
    }
}
