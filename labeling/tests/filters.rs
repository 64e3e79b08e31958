//! Closed-form checks of the slope, step and roughness filters and their combination.

mod common;

use common::{heights, square_grid, SeededRng};
use mlmap_labeling::{
    compute_traversability, roughness, slope_angle, slope_score, step_heights, step_score, surface_normals, GridLayer,
    RoughnessParams, SlopeParams, StepParams, TraversabilityParams,
};

#[test]
fn tilted_plane_gives_its_normal_slope_angle_and_score() {
    let g = square_grid(40, 0.1);
    let alpha: f64 = 0.4;
    // Rising along the direction 30° from x.
    let (dx, dy) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let layer = heights(g, |x, y| alpha.tan() * (dx * x + dy * y));
    let normals = surface_normals(&layer, 0.3);
    let angle = slope_angle(&normals);
    let want_normal = [-alpha.sin() * dx, -alpha.sin() * dy, alpha.cos()];
    for iy in 0..40 {
        for ix in 0..40 {
            let a = angle.get(ix, iy).unwrap() as f64;
            assert!((a - alpha).abs() < 1e-3, "cell ({ix},{iy}): θ = {a}");
            let n = normals.get(ix, iy).unwrap();
            for k in 0..3 {
                assert!((n[k] as f64 - want_normal[k]).abs() < 1e-3, "normal {n:?}");
            }
        }
    }
    let score = slope_score(&angle, &SlopeParams { critical_value: 1.0 });
    let s = score.get(20, 20).unwrap() as f64;
    assert!((s - (1.0 - alpha / 1.0)).abs() < 1e-3, "score {s}");
    // Steeper than θ_crit: score 0.
    let critical = slope_score(&angle, &SlopeParams { critical_value: 0.3 });
    assert_eq!(critical.get(20, 20), Some(0.0));
}

#[test]
fn flat_plane_and_sparse_cells_give_upward_normals() {
    let g = square_grid(10, 0.1);
    let flat = heights(g, |_, _| 1.5);
    let angle = slope_angle(&surface_normals(&flat, 0.3));
    assert!(angle.values().iter().all(|&a| a == 0.0));

    // Two known cells only: fewer than 3 points → +z.
    let mut values = vec![f32::NAN; g.len()];
    values[g.index(4, 4)] = 0.0;
    values[g.index(5, 4)] = 1.0;
    let sparse = GridLayer::from_values(g, values).unwrap();
    let normals = surface_normals(&sparse, 0.3);
    assert_eq!(normals.get(4, 4), Some([0.0, 0.0, 1.0]));
    assert!(normals.get(0, 0).unwrap()[2].is_nan());
}

fn tartan_step() -> StepParams {
    StepParams { first_window_radius: 0.11, second_window_radius: 0.11, critical_value: 0.12, critical_cell_number: 4 }
}

#[test]
fn straight_step_gives_its_height_next_to_the_edge_and_a_quarter_two_cells_away() {
    let g = square_grid(20, 0.1);
    let h = 0.3;
    // Cells ix >= 10 are raised by h.
    let layer = heights(g, |x, _| if x > 1.0 { h } else { 0.0 });
    let params = tartan_step();
    let steps = step_heights(&layer, &params);
    let local = &steps.local_height_difference;
    assert!((local.get(9, 5).unwrap() as f64 - h).abs() < 1e-6);
    assert!((local.get(10, 5).unwrap() as f64 - h).abs() < 1e-6);
    assert_eq!(local.get(8, 5), Some(0.0));

    // Next to the edge: the second window (plus shape) holds 4 critical cells → full height.
    let at_edge = steps.step_height.get(9, 5).unwrap() as f64;
    assert!((at_edge - h).abs() < 1e-6, "{at_edge}");
    // Two cells away only the neighbour towards the edge is critical → h · 1/4.
    let two_away = steps.step_height.get(8, 5).unwrap() as f64;
    assert!((two_away - h / 4.0).abs() < 1e-6, "{two_away}");
    // Far away: no step.
    assert_eq!(steps.step_height.get(2, 5), Some(0.0));

    let score = step_score(&steps.step_height, &params);
    assert_eq!(score.get(9, 5), Some(0.0));
    let want = 1.0 - (h / 4.0) / 0.12;
    assert!((score.get(8, 5).unwrap() as f64 - want).abs() < 1e-5);
    assert_eq!(score.get(2, 5), Some(1.0));
}

#[test]
fn step_below_critical_height_counts_no_critical_cell() {
    let g = square_grid(20, 0.1);
    let layer = heights(g, |x, _| if x > 1.0 { 0.1 } else { 0.0 });
    let steps = step_heights(&layer, &tartan_step());
    // max − min = 0.1 but no cell exceeds h_crit = 0.12, so N = 0 and step = 0.
    assert!((steps.local_height_difference.get(9, 5).unwrap() - 0.1).abs() < 1e-6);
    assert!(steps.step_height.values().iter().all(|&s| s == 0.0));
}

#[test]
fn isolated_spike_is_scaled_by_the_critical_cell_count() {
    let g = square_grid(21, 0.1);
    let h = 0.5f64;
    let mut values = vec![0.0f32; g.len()];
    values[g.index(10, 10)] = h as f32;
    let layer = GridLayer::from_values(g, values).unwrap();
    let mut params = tartan_step();
    // The spike is seen by the 5 cells of the plus shape; with N_crit = 4 it counts fully.
    let steps = step_heights(&layer, &params);
    assert!((steps.step_height.get(10, 10).unwrap() as f64 - h).abs() < 1e-6);
    // Cell (11, 10): of its plus shape, (11,10) and (10,10) see the spike → N = 2.
    assert!((steps.step_height.get(11, 10).unwrap() as f64 - h * 2.0 / 4.0).abs() < 1e-6);
    // Cell (12, 10): only (11, 10) is critical → N = 1.
    assert!((steps.step_height.get(12, 10).unwrap() as f64 - h / 4.0).abs() < 1e-6);
    // Cell (11, 11): neighbours (10,11) and (11,10) see the spike → N = 2.
    assert!((steps.step_height.get(11, 11).unwrap() as f64 - h / 2.0).abs() < 1e-6);

    // A larger critical cell number scales every step down.
    params.critical_cell_number = 10;
    let steps = step_heights(&layer, &params);
    assert!((steps.step_height.get(10, 10).unwrap() as f64 - h * 5.0 / 10.0).abs() < 1e-6);
}

#[test]
fn gaussian_noise_on_a_flat_plane_gives_roughness_near_its_std() {
    let g = square_grid(100, 0.1);
    let sigma = 0.02;
    let mut rng = SeededRng::new(7);
    let values: Vec<f32> = (0..g.len()).map(|_| (sigma * rng.normal()) as f32).collect();
    let layer = GridLayer::from_values(g, values).unwrap();
    let normals = surface_normals(&layer, 0.5);
    let rough = roughness(&layer, &normals, 0.5);
    // Interior cells only (full 81-cell neighbourhoods).
    let mut sum = 0.0;
    let mut count = 0.0;
    for iy in 5..95 {
        for ix in 5..95 {
            sum += rough.get(ix, iy).unwrap() as f64;
            count += 1.0;
        }
    }
    let mean = sum / count;
    // A fitted plane absorbs 3 of the 81 degrees of freedom: expected ≈ σ·√(78/80) ≈ 0.987σ.
    assert!((mean / sigma - 1.0).abs() < 0.05, "mean roughness {mean} vs σ {sigma}");
}

#[test]
fn roughness_of_a_plane_is_zero_and_of_a_known_pattern_is_exact() {
    let g = square_grid(10, 0.1);
    let plane = heights(g, |x, y| 0.2 * x - 0.1 * y);
    let normals = surface_normals(&plane, 0.3);
    let rough = roughness(&plane, &normals, 0.15);
    assert!(rough.values().iter().all(|&r| r.abs() < 1e-5));

    // Plus-shaped neighbourhood (5 cells), heights 0 except the centre at d:
    // distances to the horizontal plane through the mean are d·(4/5), −d/5 (×4);
    // Σ = d²(16/25 + 4/25) = 0.8 d², std = √(0.8 d² / 4) = d/√5.
    let d = 0.1f64;
    let mut values = vec![0.0f32; g.len()];
    values[g.index(5, 5)] = d as f32;
    let layer = GridLayer::from_values(g, values).unwrap();
    let flat = surface_normals(&heights(g, |_, _| 0.0), 0.3);
    let rough = roughness(&layer, &flat, 0.11);
    let r = rough.get(5, 5).unwrap() as f64;
    assert!((r - d / 5f64.sqrt()).abs() < 1e-6, "{r}");
    let score =
        mlmap_labeling::roughness_score(&rough, &RoughnessParams { estimation_radius: 0.11, critical_value: 0.05 });
    let want = 1.0 - (d / 5f64.sqrt()) / 0.05;
    assert!((score.get(5, 5).unwrap() as f64 - want).abs() < 1e-5);
}

#[test]
fn traversability_is_the_weighted_sum_and_unknown_stays_unknown() {
    let g = square_grid(30, 0.1);
    let alpha: f64 = 0.3;
    let mut layer = heights(g, |x, _| alpha.tan() * x);
    layer.values_mut()[g.index(3, 3)] = f32::NAN;
    let params = TraversabilityParams::default();
    let map = compute_traversability(&layer, &params).unwrap();

    let (ix, iy) = (15, 15);
    let s = map.slope_score.get(ix, iy).unwrap();
    let st = map.step_score.get(ix, iy).unwrap();
    let r = map.roughness_score.get(ix, iy).unwrap();
    let t = map.traversability.get(ix, iy).unwrap();
    assert!(((s + st + r) / 3.0 - t).abs() < 1e-6);
    assert!((s as f64 - (1.0 - alpha)).abs() < 1e-3);
    // A 0.3 rad plane rises 3 cm per cell: max − min in the plus shape is ~6 cm < h_crit.
    assert_eq!(st, 1.0);
    assert!(r.abs() <= 1.0 && r > 0.99);

    for layer in [
        &map.slope,
        &map.slope_score,
        &map.step_height,
        &map.step_score,
        &map.roughness,
        &map.roughness_score,
        &map.traversability,
    ] {
        assert!(layer.get(3, 3).unwrap().is_nan());
    }
    assert!(map.normals.get(3, 3).unwrap()[2].is_nan());
    assert_eq!(map.is_traversable_at(0.35, 0.35), None);
    assert_eq!(map.is_traversable_at(1.55, 1.55), Some(true));
}

#[test]
fn paper_rule_zeroes_a_cell_with_one_critical_characteristic() {
    let g = square_grid(30, 0.1);
    let layer = heights(g, |x, _| if x > 1.5 { 0.5 } else { 0.0 });
    let mut params = TraversabilityParams::default();
    let summed = compute_traversability(&layer, &params).unwrap();
    params.zero_if_any_critical = true;
    let zeroed = compute_traversability(&layer, &params).unwrap();
    // Two cells before the edge: flat and smooth, but the step filter sees
    // one critical neighbour, step = 0.5/4 = 0.125 > h_crit.
    let (ix, iy) = (13, 10);
    assert!((summed.step_height.get(ix, iy).unwrap() - 0.125).abs() < 1e-6);
    assert_eq!(summed.step_score.get(ix, iy), Some(0.0));
    assert!((summed.traversability.get(ix, iy).unwrap() - 2.0 / 3.0).abs() < 1e-6);
    assert_eq!(zeroed.traversability.get(ix, iy), Some(0.0));
    // Far from the step both agree.
    assert_eq!(summed.traversability.get(3, 10), zeroed.traversability.get(3, 10));
}

#[test]
fn output_does_not_depend_on_the_thread_count() {
    let g = square_grid(120, 0.1);
    let mut rng = SeededRng::new(11);
    let values: Vec<f32> =
        (0..g.len()).map(|i| if i % 17 == 0 { f32::NAN } else { (0.05 * rng.normal()) as f32 }).collect();
    let layer = GridLayer::from_values(g, values).unwrap();
    let params = TraversabilityParams::kitti();
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| compute_traversability(&layer, &params).unwrap())
    };
    let one = run(1);
    let two = run(2);
    let bits = |l: &GridLayer| l.values().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&one.traversability), bits(&two.traversability));
    assert_eq!(bits(&one.roughness), bits(&two.roughness));
}

#[test]
fn invalid_parameters_are_errors_not_panics() {
    let g = square_grid(5, 0.1);
    let layer = heights(g, |_, _| 0.0);
    let mut params = TraversabilityParams::default();
    params.weights.slope = 0.9;
    assert!(compute_traversability(&layer, &params).is_err());
    let mut params = TraversabilityParams::default();
    params.step.critical_cell_number = 0;
    let err = compute_traversability(&layer, &params).unwrap_err().to_string();
    assert!(err.contains("critical_cell_number"), "{err}");
}
