//! The map's queries and merge: `cells_in_box`, `cast_ray`, `Map::merge`.

use mlmap::config::RawConfig;
use mlmap_core::{CellState, Map, Scan};

/// A map of 0.1 m cells with the given layers; `extra` overrides the base parameters.
fn map(extra: &str) -> Map {
    let mut cfg = RawConfig::default();
    let base = "resolution: 0.1\nblock_depth: 3\nnum_class: 3\nsf2: 10.0\nell: 0.2\nfree_resolution: 0.3\nvar_thresh: 1000.0\n";
    cfg.load_str(base, "test").unwrap();
    cfg.load_str(extra, "test layers").unwrap();
    mlmap::setup::new_map(&cfg).unwrap()
}

/// A 1 m × 1 m wall at x = `x`, seen from the origin; class 1 below z = 0, class 2 above.
fn wall(x: f32) -> Scan {
    let points: Vec<[f32; 3]> =
        (0..400).map(|i| [x, -0.5 + (i % 20) as f32 * 0.05, -0.5 + (i / 20) as f32 * 0.05]).collect();
    let labels = Some(points.iter().map(|p| if p[2] < 0.0 { 1 } else { 2 }).collect());
    Scan { points, labels, origin: [0.0; 3], ..Default::default() }
}

#[test]
fn cells_in_box_are_the_known_cells_whose_centres_are_inside() {
    let mut m = map("layers: [{type: occupancy}]");
    m.insert(&wall(2.0)).unwrap();
    let (min, max) = ([1.5, -0.3, -0.3], [2.5, 0.3, 0.3]);
    let cells = m.cells_in_box("occupancy", min, max).unwrap();
    assert!(cells.iter().any(|(_, v)| v.state == CellState::Occupied));
    assert!(cells.iter().any(|(_, v)| v.state == CellState::Free), "the beams free the space before the wall");
    let geo = m.geometry();
    for (c, v) in &cells {
        let p = geo.cell_center(*c);
        assert!((0..3).all(|a| p[a] >= min[a] && p[a] <= max[a]), "{p:?} outside the box");
        assert!(v.state.is_known());
        assert_eq!(m.layer_value_at("occupancy", p).unwrap().unwrap().state, v.state);
    }
    // Every known cell of the box is listed: probe the lattice inside it.
    let mut known = 0;
    for ix in 15..25 {
        for iy in -3..3 {
            for iz in -3..3 {
                let p = [(ix as f64 + 0.5) * 0.1, (iy as f64 + 0.5) * 0.1, (iz as f64 + 0.5) * 0.1];
                known += m.layer_value_at("occupancy", p).unwrap().is_some_and(|v| v.state.is_known()) as usize;
            }
        }
    }
    assert_eq!(cells.len(), known);
    assert!(m.cells_in_box("nope", min, max).unwrap_err().to_string().contains("nope"));
}

#[test]
fn a_ray_stops_at_the_first_occupied_cell() {
    let mut m = map("layers: [{type: occupancy}]");
    m.insert(&wall(2.0)).unwrap();
    let (d, cell, v) = m.cast_ray("occupancy", [0.05, 0.05, 0.05], [1.0, 0.0, 0.0], 10.0).unwrap().expect("the wall");
    assert!((1.7..=2.1).contains(&d), "hit at {d} m");
    assert_eq!(v.state, CellState::Occupied);
    assert!((m.geometry().cell_center(cell)[0] - 2.0).abs() < 0.3);
    assert!(m.cast_ray("occupancy", [0.05, 0.05, 0.05], [-1.0, 0.0, 0.0], 10.0).unwrap().is_none(), "nothing behind");
    assert!(m.cast_ray("occupancy", [0.05, 0.05, 0.05], [1.0, 0.0, 0.0], 1.0).unwrap().is_none(), "beyond the range");
    assert!(m.cast_ray("occupancy", [0.0; 3], [0.0; 3], 10.0).is_err(), "no direction");
}

#[test]
fn merged_maps_hold_the_evidence_of_both() {
    let layers = "layers: [{type: semantic}, {type: occupancy}]";
    let (mut a, mut b, mut both) = (map(layers), map(layers), map(layers));
    a.insert(&wall(2.0)).unwrap();
    b.insert(&wall(3.0)).unwrap();
    both.insert(&wall(2.0)).unwrap();
    both.insert(&wall(3.0)).unwrap();
    a.merge(&b).unwrap();
    assert_eq!(a.scans(), 2);
    for (name, layer) in [("semantic", 0), ("occupancy", 1)] {
        let (_, ga) = a.layers().nth(layer).unwrap();
        let (_, gb) = both.layers().nth(layer).unwrap();
        assert_eq!(ga.sorted_keys(), gb.sorted_keys(), "{name}: blocks");
        for k in ga.sorted_keys() {
            for (x, y) in ga.block(k).unwrap().cells().flatten().zip(gb.block(k).unwrap().cells().flatten()) {
                assert!((x - y).abs() <= 1e-5 * x.abs().max(1.0), "{name}: {x} vs {y}");
            }
        }
    }
    let other = map("resolution: 0.2\nlayers: [{type: semantic}, {type: occupancy}]");
    assert!(a.merge(&other).is_err(), "different parameters");
    assert!(a.merge(&map("layers: [{type: semantic}]")).is_err(), "different layers");
}
