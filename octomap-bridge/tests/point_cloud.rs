//! liboctomap's own ray casting through `insert_point_cloud`: a wall seen from an origin.

use approx::assert_abs_diff_eq;
use octomap_bridge::{Error, OcTree, SensorModel};

const ORIGIN: [f64; 3] = [0.05, 0.05, 0.05];
const WALL_X: f32 = 2.05;

/// A 2 m x 2 m wall of points at voxel centres in the plane x = 2.05.
fn wall() -> Vec<[f32; 3]> {
    let mut points = Vec::new();
    for j in -10..10 {
        for k in -10..10 {
            points.push([WALL_X, 0.05 + 0.1 * j as f32, 0.05 + 0.1 * k as f32]);
        }
    }
    points
}

fn scanned_wall(model: &SensorModel, max_range: Option<f64>) -> OcTree {
    let mut tree = OcTree::new(0.1).unwrap();
    tree.set_sensor_model(model).unwrap();
    tree.insert_point_cloud(&wall(), ORIGIN, max_range).unwrap();
    tree
}

#[test]
fn the_wall_is_occupied_the_rays_free_and_the_rest_unknown() {
    let model = SensorModel::default();
    let tree = scanned_wall(&model, None);

    for [x, y, z] in wall() {
        let occupancy = tree.search(f64::from(x), f64::from(y), f64::from(z));
        assert_abs_diff_eq!(occupancy.unwrap(), model.prob_hit, epsilon = 1e-6);
    }
    // Along the ray to the wall's centre, every voxel got exactly one miss.
    for step in 0..20 {
        let x = 0.05 + 0.1 * f64::from(step);
        let occupancy = tree.search(x, 0.05, 0.05).unwrap();
        assert_abs_diff_eq!(occupancy, model.prob_miss, epsilon = 1e-6);
    }
    // Behind the wall, behind the sensor, beside the cone of rays, above it.
    for [x, y, z] in [[2.55, 0.05, 0.05], [-1.0, 0.05, 0.05], [0.05, 3.0, 0.05], [1.0, 0.05, 2.0]] {
        assert_eq!(tree.search(x, y, z), None, "({x}, {y}, {z}) was never observed");
    }
    let occupied = tree.leaves().unwrap().iter().filter(|leaf| leaf.occupancy() > 0.5).count();
    assert_eq!(occupied, wall().len());
}

#[test]
fn the_sensor_model_sets_the_update() {
    let model = SensorModel { prob_hit: 0.9, prob_miss: 0.2, ..SensorModel::default() };
    let tree = scanned_wall(&model, None);
    let read_back = tree.sensor_model();
    assert_abs_diff_eq!(read_back.prob_hit, 0.9, epsilon = 1e-6);
    assert_abs_diff_eq!(read_back.prob_miss, 0.2, epsilon = 1e-6);
    assert_abs_diff_eq!(tree.search(2.05, 0.05, 0.05).unwrap(), 0.9, epsilon = 1e-6);
    assert_abs_diff_eq!(tree.search(1.05, 0.05, 0.05).unwrap(), 0.2, epsilon = 1e-6);
}

#[test]
fn repeated_scans_accumulate_log_odds_up_to_the_clamp() {
    let mut tree = OcTree::new(0.1).unwrap();
    let hit = (0.7_f64 / 0.3).ln();
    for scans in 1..=4 {
        tree.insert_point_cloud(&wall(), ORIGIN, None).unwrap();
        let expected_log_odds = (hit * f64::from(scans)).min((0.971_f64 / 0.029).ln());
        let expected = 1.0 / (1.0 + (-expected_log_odds).exp());
        assert_abs_diff_eq!(tree.search(2.05, 0.05, 0.05).unwrap(), expected, epsilon = 1e-5);
    }
}

#[test]
fn max_range_clears_space_but_marks_nothing_beyond_it() {
    let tree = scanned_wall(&SensorModel::default(), Some(1.0));
    assert!(tree.search(0.55, 0.05, 0.05).unwrap() < 0.5);
    assert_eq!(tree.search(1.55, 0.05, 0.05), None);
    assert_eq!(tree.search(2.05, 0.05, 0.05), None);
    assert!(tree.leaves().unwrap().iter().all(|leaf| leaf.occupancy() < 0.5));
}

#[test]
fn non_finite_points_are_skipped_and_a_non_finite_origin_refused() {
    let mut tree = OcTree::new(0.1).unwrap();
    let points = [[f32::NAN, 0.0, 0.0], [1.05, 0.05, 0.05], [f32::INFINITY, 1.0, 1.0]];
    tree.insert_point_cloud(&points, ORIGIN, None).unwrap();
    assert!(tree.search(1.05, 0.05, 0.05).unwrap() > 0.5);

    let error = tree.insert_point_cloud(&points, [f64::NAN, 0.0, 0.0], None).unwrap_err();
    assert!(matches!(error, Error::OutOfBounds { .. }), "{error}");
}
