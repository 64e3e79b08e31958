//! Kalman fusion, Mahalanobis gate, multiple returns and map motion.

use mlmap_core::{Scan, Transform};
use mlmap_labeling::{CellUpdate, ElevationMap, ElevationMapParams, SensorModel};

fn laser_params(min_radius: f64) -> ElevationMapParams {
    ElevationMapParams {
        resolution: 0.1,
        length_in_x: 4.0,
        length_in_y: 4.0,
        robot_centric: false,
        min_variance: 1e-9,
        sensor_processor: SensorModel::Laser { min_radius, beam_angle: 0.0, beam_constant: 0.0 },
        ..ElevationMapParams::default()
    }
}

#[test]
fn repeated_measurements_reduce_the_variance_as_one_over_n() {
    let sigma = 0.1;
    let mut map = ElevationMap::new(laser_params(sigma), [0.0, 0.0]).unwrap();
    // A point straight below the sensor: the height variance is the beam variance σ².
    for n in 1..=20u32 {
        let z = if n % 2 == 0 { 0.01 } else { -0.01 };
        let scan = Scan::in_map_frame(vec![[0.05, 0.05, z]], [0.05, 0.05, 2.0]);
        map.integrate_scan(&scan);
        let (h, var) = map.cell(0.05, 0.05).unwrap();
        let want = sigma * sigma / n as f64;
        assert!((var - want).abs() < 1e-9 * want.max(1.0), "n = {n}: {var} vs {want}");
        // The fused height is the running mean of ±1 cm measurements.
        let mean = if n % 2 == 0 { 0.0 } else { -0.01 / n as f64 };
        assert!((h - mean).abs() < 1e-7, "n = {n}: h = {h}");
    }
}

#[test]
fn mahalanobis_gate_rejects_an_outlier_from_a_later_scan() {
    let mut params = laser_params(0.1);
    params.multi_height_noise = 0.001;
    let mut map = ElevationMap::new(params, [0.0, 0.0]).unwrap();
    map.begin_scan();
    assert_eq!(map.add_measurement(0.0, 0.0, 0.0, 0.01).unwrap(), Some(CellUpdate::Initialized));
    map.begin_scan();
    // σ = 0.1, gate 2.5σ = 0.25: 0.2 passes, 1.0 does not.
    assert_eq!(map.add_measurement(0.0, 0.0, 0.2, 0.01).unwrap(), Some(CellUpdate::Fused));
    let (h, var) = map.cell(0.0, 0.0).unwrap();
    assert!((h - 0.1).abs() < 1e-12 && (var - 0.005).abs() < 1e-12);
    map.begin_scan();
    assert_eq!(map.add_measurement(0.0, 0.0, 1.0, 0.01).unwrap(), Some(CellUpdate::RejectedOutlier));
    let (h2, var2) = map.cell(0.0, 0.0).unwrap();
    assert_eq!(h2, h);
    assert!((var2 - (0.005 + 0.001)).abs() < 1e-12, "multi-height noise widens the variance");
}

#[test]
fn several_returns_in_one_scan_keep_the_highest_surface() {
    let mut map = ElevationMap::new(laser_params(0.01), [0.0, 0.0]).unwrap();
    map.begin_scan();
    map.add_measurement(0.0, 0.0, 0.0, 1e-4).unwrap();
    assert_eq!(map.add_measurement(0.0, 0.0, 0.5, 1e-4).unwrap(), Some(CellUpdate::ReplacedByHigher));
    assert_eq!(map.add_measurement(0.0, 0.0, 0.1, 1e-4).unwrap(), Some(CellUpdate::IgnoredLower));
    // A second return on the same top surface is fused.
    assert_eq!(map.add_measurement(0.0, 0.0, 0.502, 1e-4).unwrap(), Some(CellUpdate::Fused));
    let (h, _) = map.cell(0.0, 0.0).unwrap();
    assert!((h - 0.501).abs() < 1e-12);
}

#[test]
fn variance_is_clamped_and_too_large_a_variance_is_forgotten() {
    let mut params = laser_params(0.0);
    params.min_variance = 1e-4;
    params.max_variance = 1.0;
    params.multi_height_noise = 0.6;
    let mut map = ElevationMap::new(params, [0.0, 0.0]).unwrap();
    map.begin_scan();
    map.add_measurement(0.0, 0.0, 0.0, 0.0).unwrap();
    assert_eq!(map.cell(0.0, 0.0).unwrap().1, 1e-4, "raised to min_variance");
    map.begin_scan();
    map.add_measurement(0.0, 0.0, 0.0, 0.5).unwrap();
    assert_eq!(map.cell(0.0, 0.0).unwrap().1, 1e-4, "fusion never goes below min_variance");
    // Two outliers push the variance past max_variance: the next measurement replaces the height.
    for _ in 0..2 {
        map.begin_scan();
        map.add_measurement(0.0, 0.0, 5.0, 1e-4).unwrap();
    }
    assert!(map.cell(0.0, 0.0).unwrap().1.is_infinite());
    map.begin_scan();
    assert_eq!(map.add_measurement(0.0, 0.0, 5.0, 1e-4).unwrap(), Some(CellUpdate::Initialized));
    assert_eq!(map.cell(0.0, 0.0).unwrap().0, 5.0);
}

#[test]
fn perfect_sensor_gives_the_minimum_variance_and_laser_grows_with_range() {
    let mut params = ElevationMapParams::tartan_air();
    params.length_in_x = 10.0;
    params.length_in_y = 10.0;
    let mut map = ElevationMap::new(params, [0.0, 0.0]).unwrap();
    map.integrate_scan(&Scan::in_map_frame(vec![[1.0, 1.0, 0.0]], [0.0, 0.0, 1.0]));
    assert_eq!(map.cell(1.0, 1.0).unwrap().1, 1e-4);

    let mut params = ElevationMapParams::kitti();
    params.min_variance = 1e-9;
    let mut map = ElevationMap::new(params, [0.0, 0.0]).unwrap();
    // Horizontal beams at 5 m and 20 m: lateral std = 0.0015 + 0.0006 r.
    let scan = Scan::in_map_frame(vec![[5.0, 0.0, 0.0], [20.0, 0.0, 0.0]], [0.0, 0.0, 0.0]);
    map.integrate_scan(&scan);
    let near = map.cell(5.0, 0.0).unwrap().1;
    let far = map.cell(20.0, 0.0).unwrap().1;
    assert!((near - (0.0015 + 0.003f64).powi(2)).abs() < 1e-12);
    assert!((far - (0.0015 + 0.012f64).powi(2)).abs() < 1e-12);
}

#[test]
fn scans_in_the_sensor_frame_are_moved_to_the_map() {
    let mut params = laser_params(0.05);
    params.length_in_x = 10.0;
    params.length_in_y = 10.0;
    let mut map = ElevationMap::new(params, [0.0, 0.0]).unwrap();
    let to_map = Transform::from_translation([2.0, 1.0, 1.5]);
    let scan = Scan::in_sensor_frame(vec![[0.0, 0.0, -1.5]], to_map);
    map.integrate_scan(&scan);
    let (h, _) = map.cell(2.0, 1.0).unwrap();
    assert!(h.abs() < 1e-6);
}

#[test]
fn robot_centric_map_follows_the_sensor_and_keeps_the_overlap() {
    let mut params = laser_params(0.05);
    params.robot_centric = true;
    let mut map = ElevationMap::new(params, [0.0, 0.0]).unwrap();
    map.integrate_scan(&Scan::in_map_frame(vec![[1.5, 0.0, 0.3]], [0.0, 0.0, 2.0]));
    map.integrate_scan(&Scan::in_map_frame(vec![[2.5, 0.0, 0.7]], [1.0, 0.0, 2.0]));
    let g = map.geometry();
    assert!((g.center()[0] - 1.0).abs() < 1e-9);
    // The first point is still inside the moved map, with its height.
    assert!((map.cell(1.5, 0.0).unwrap().0 - 0.3).abs() < 1e-6);
    assert!((map.cell(2.5, 0.0).unwrap().0 - 0.7).abs() < 1e-6);
    // Moving 10 m away leaves nothing of the old map.
    map.recenter([11.0, 0.0]);
    assert_eq!(map.elevation_layer().known_count(), 0);
}

#[test]
fn bad_input_is_an_error_or_skipped() {
    let mut params = laser_params(0.05);
    params.resolution = -1.0;
    assert!(ElevationMap::new(params, [0.0, 0.0]).is_err());
    let mut map = ElevationMap::new(laser_params(0.05), [0.0, 0.0]).unwrap();
    map.begin_scan();
    assert!(map.add_measurement(f64::NAN, 0.0, 0.0, 0.1).is_err());
    assert!(map.add_measurement(0.0, 0.0, 0.0, -1.0).is_err());
    assert_eq!(map.add_measurement(100.0, 0.0, 0.0, 0.1).unwrap(), None);
    let stats = map.integrate_points(&[[f32::NAN, 0.0, 0.0], [50.0, 0.0, 0.0]], [0.0; 3]);
    assert_eq!((stats.invalid, stats.outside_map), (1, 1));
}
