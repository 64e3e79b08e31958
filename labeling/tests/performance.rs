//! Filtering a full-size grid stays well under a second in release builds.

use std::time::{Duration, Instant};

use mlmap_labeling::{compute_traversability, GridGeometry, GridLayer, TraversabilityParams};

fn rough_terrain(length: f64, resolution: f64) -> GridLayer {
    let g = GridGeometry::centered([0.0, 0.0], [length, length], resolution).unwrap();
    GridLayer::from_fn(g, |x, y| {
        (0.3 * (0.7 * x).sin() * (0.5 * y).cos() + 0.02 * (13.0 * x * y).sin()) as f32
    })
}

fn time(layer: &GridLayer, params: &TraversabilityParams) -> Duration {
    let start = Instant::now();
    let map = compute_traversability(layer, params).unwrap();
    let elapsed = start.elapsed();
    assert_eq!(map.traversability.known_count(), layer.geometry().len());
    elapsed
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "timing is meaningful in release builds only"
)]
fn kitti_and_tartan_grids_filter_in_well_under_a_second() {
    let kitti = time(&rough_terrain(80.0, 0.2), &TraversabilityParams::kitti());
    let tartan = time(
        &rough_terrain(20.0, 0.1),
        &TraversabilityParams::tartan_air(),
    );
    let tartan_full = time(
        &rough_terrain(80.0, 0.1),
        &TraversabilityParams::tartan_air(),
    );
    eprintln!("80 m @ 0.2 (KITTI): {kitti:?}; 20 m @ 0.1 (TartanAir): {tartan:?}; 80 m @ 0.1: {tartan_full:?}");
    assert!(kitti < Duration::from_millis(500), "{kitti:?}");
    assert!(tartan < Duration::from_millis(500), "{tartan:?}");
}
