//! Projection of a grid into a synthetic downward-looking camera.

mod common;

use common::heights;
use mlmap_core::Transform;
use mlmap_labeling::{
    and_with_semantic_traversability, compute_traversability, depth_from_u16, project_traversability, CameraIntrinsics,
    DepthImage, GridGeometry, ProjectionOptions, TraversabilityParams, UNKNOWN,
};

const W: usize = 40;
const H: usize = 30;
// The quarter-pixel principal point keeps back-projected points 2.5 cm off cell boundaries.
const INTRINSICS: CameraIntrinsics = CameraIntrinsics { fx: 20.0, fy: 20.0, cx: 20.25, cy: 15.25 };

/// Camera at (0, 0, height) looking straight down: optical x → map x, y → −y, z → −z.
fn downward_camera(height: f64) -> Transform {
    Transform::from_row_major(&[1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0, height])
}

fn flat_map(unknown_patch: bool) -> mlmap_labeling::TraversabilityMap {
    let g = GridGeometry::centered([0.0, 0.0], [20.0, 20.0], 0.1).unwrap();
    let mut layer = heights(g, |_, _| 0.0);
    if unknown_patch {
        // Unknown elevation for x in [1, 2), y in [1, 2).
        for iy in 0..g.size()[1] {
            for ix in 0..g.size()[0] {
                let [x, y] = g.cell_center(ix, iy);
                if (1.0..2.0).contains(&x) && (1.0..2.0).contains(&y) {
                    layer.values_mut()[g.index(ix, iy)] = f32::NAN;
                }
            }
        }
    }
    compute_traversability(&layer, &TraversabilityParams::default()).unwrap()
}

/// The labels of a depth image taken by the downward camera 2 m above the map.
fn from_two_metres(map: &mlmap_labeling::TraversabilityMap, depth: &[f32], options: &ProjectionOptions) -> Vec<u8> {
    project_traversability(map, &DepthImage::new(W, H, depth).unwrap(), &INTRINSICS, &downward_camera(2.0), options)
        .unwrap()
}

#[test]
fn flat_ground_gives_ones_where_depth_is_valid_and_255_where_it_is_zero() {
    let map = flat_map(false);
    let mut depth = vec![2.0f32; W * H];
    let invalid = [0usize, 7, W * 10 + 3, W * H - 1];
    for &i in &invalid {
        depth[i] = 0.0;
    }
    let labels = from_two_metres(&map, &depth, &ProjectionOptions::default());
    for (i, &label) in labels.iter().enumerate() {
        let want = if invalid.contains(&i) { UNKNOWN } else { 1 };
        assert_eq!(label, want, "pixel {i}");
    }
    // The original's convention writes 0 for the invalid pixels instead.
    let legacy =
        from_two_metres(&map, &depth, &ProjectionOptions { unknown_as_untraversable: true, ..Default::default() });
    assert!(invalid.iter().all(|&i| legacy[i] == 0));
}

#[test]
fn pixels_over_unknown_cells_are_unknown_and_land_where_the_pinhole_says() {
    let map = flat_map(true);
    let depth = vec![2.0f32; W * H];
    let labels = from_two_metres(&map, &depth, &ProjectionOptions::default());
    for v in 0..H {
        for u in 0..W {
            // x = (u − cx)/fx · d, map y = −(v − cy)/fy · d.
            let x = (u as f64 - 20.25) / 20.0 * 2.0;
            let y = -(v as f64 - 15.25) / 20.0 * 2.0;
            let inside = (1.0..2.0).contains(&x) && (1.0..2.0).contains(&y);
            let label = labels[v * W + u];
            // Cells at the patch border see unknown neighbours but are themselves known.
            let want = if inside { UNKNOWN } else { 1 };
            assert_eq!(label, want, "pixel ({u}, {v}) → ({x}, {y})");
        }
    }
}

#[test]
fn height_check_marks_points_off_the_surface_unknown() {
    let map = flat_map(false);
    let mut depth = vec![2.0f32; W * H];
    // A pixel that sees something 1 m above the ground.
    depth[W * 15 + 20] = 1.0;
    let image = DepthImage::new(W, H, &depth).unwrap();
    let original =
        project_traversability(&map, &image, &INTRINSICS, &downward_camera(2.0), &ProjectionOptions::default())
            .unwrap();
    assert_eq!(original[W * 15 + 20], 1, "the original ignores the height");
    let checked = project_traversability(
        &map,
        &image,
        &INTRINSICS,
        &downward_camera(2.0),
        &ProjectionOptions { max_height_difference: Some(0.3), ..Default::default() },
    )
    .unwrap();
    assert_eq!(checked[W * 15 + 20], UNKNOWN);
    assert_eq!(checked[W * 15 + 21], 1);
}

#[test]
fn untraversable_cells_project_to_zero_and_semantics_filter_false_positives() {
    let g = GridGeometry::centered([0.0, 0.0], [20.0, 20.0], 0.1).unwrap();
    // A 1 m wall for x >= 1: the cells near it are untraversable.
    let layer = heights(g, |x, _| if x >= 1.0 { 1.0 } else { 0.0 });
    let map = compute_traversability(&layer, &TraversabilityParams::default()).unwrap();
    let depth = vec![2.0f32; W * H];
    let labels = from_two_metres(&map, &depth, &ProjectionOptions::default());
    // u = 31 → x = 1.075 (first raised cell, next to the edge) → 0; u = 10 → x = −1.025 → 1.
    assert_eq!(labels[15 * W + 31], 0);
    assert_eq!(labels[15 * W + 10], 1);

    let mut semantic = vec![1u8; W * H];
    semantic[15 * W + 10] = 0;
    let filtered = and_with_semantic_traversability(&labels, &semantic).unwrap();
    assert_eq!(filtered[15 * W + 10], 0);
    assert_eq!(filtered[15 * W + 31], 0);
    assert_eq!(filtered[15 * W + 11], 1);
}

#[test]
fn bad_sizes_and_intrinsics_are_errors() {
    let map = flat_map(false);
    let depth = vec![2.0f32; 10];
    assert!(DepthImage::new(W, H, &depth).is_err());
    let depth = vec![2.0f32; W * H];
    let bad = CameraIntrinsics { fx: 0.0, ..INTRINSICS };
    let result = project_traversability(
        &map,
        &DepthImage::new(W, H, &depth).unwrap(),
        &bad,
        &downward_camera(2.0),
        &ProjectionOptions::default(),
    );
    assert!(result.is_err());
}

#[test]
fn u16_depth_treats_zero_and_saturation_as_invalid() {
    let d = depth_from_u16(&[0, 1500, u16::MAX], 1000.0).unwrap();
    assert_eq!(d, vec![0.0, 1.5, 0.0]);
    assert!(depth_from_u16(&[1], 0.0).is_err());
}
