//! Back-projection of synthetic camera frames lands on the world's surfaces.

mod common;

use mlmap_core::TRAVERSABILITY;
use mlmap_frontend::{backproject, BackprojectError, Intrinsics, Segmentation, Segmenter};
use mlmap_sim::{CameraFrame, NO_SURFACE};

const CLASSES: usize = 14;

fn intrinsics(frame: &CameraFrame) -> Intrinsics {
    Intrinsics { fx: frame.rgbd.fx, fy: frame.rgbd.fy, cx: frame.rgbd.cx, cy: frame.rgbd.cy }
}

/// A segmentation that is exactly the frame's truth (one-hot probabilities).
fn truth_segmentation(frame: &CameraFrame) -> Segmentation {
    let n = frame.rgbd.width * frame.rgbd.height;
    let mut class_probabilities = vec![0.0; CLASSES * n];
    for (i, &c) in frame.truth_class.iter().enumerate() {
        class_probabilities[c as usize * n + i] = 1.0;
    }
    let traversable_probability = frame.truth_traversable.iter().map(|&t| if t == 1 { 1.0 } else { 0.0 }).collect();
    Segmentation {
        width: frame.rgbd.width,
        height: frame.rgbd.height,
        num_classes: CLASSES,
        classes: frame.truth_class.clone(),
        class_probabilities,
        traversable_probability,
    }
}

#[test]
fn points_lie_on_surfaces_with_their_labels() {
    let world = common::world();
    for i in [0, world.len() / 2] {
        let frame = world.camera(i);
        let seg = truth_segmentation(&frame);
        let scan = backproject(&seg, &frame.rgbd.depth, intrinsics(&frame), frame.rgbd.camera_to_world, 1).unwrap();
        let (w, n) = (frame.rgbd.width, frame.rgbd.width * frame.rgbd.height);
        let valid: Vec<usize> = (0..n).filter(|&k| frame.rgbd.depth[k] > 0.0).collect();
        assert_eq!(scan.len(), valid.len());
        assert!(scan.len() > n / 2, "frame {i}: only {} of {n} pixels have depth", scan.len());
        assert_eq!(scan.origin, frame.rgbd.camera_to_world.translation());
        let labels = scan.labels.as_ref().unwrap();
        let trav = scan.field(TRAVERSABILITY).unwrap();
        assert_eq!(labels.len(), scan.len());
        assert_eq!(trav.len(), scan.len());

        let map_points = scan.map_points();
        let origin = frame.rgbd.camera_to_world.translation();
        let noise = world.config().camera.depth_noise_std;
        let (mut on_surface, mut same_class) = (0, 0);
        for (j, &k) in valid.iter().enumerate() {
            let (u, v) = (k % w, k / w);
            let p = scan.points[j];
            // the optical-axis depth is the frame's depth, and the point projects
            // back onto its pixel
            assert_eq!(p[2], frame.rgbd.depth[k]);
            assert!((p[0] as f64 / p[2] as f64 * frame.rgbd.fx + frame.rgbd.cx - u as f64).abs() < 1e-3);
            assert!((p[1] as f64 / p[2] as f64 * frame.rgbd.fy + frame.rgbd.cy - v as f64).abs() < 1e-3);
            assert_eq!(labels[j], frame.truth_class[k] as u32);
            assert_eq!(trav[j], if frame.truth_traversable[k] == 1 { 1.0 } else { 0.0 });
            assert_ne!(frame.truth_traversable[k], NO_SURFACE);

            // compare with the exact surface along the pixel's ray
            let q = map_points[j];
            let dir = [q[0] as f64 - origin[0], q[1] as f64 - origin[1], q[2] as f64 - origin[2]];
            let range = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
            let (hit, truth) = world.cast_ray(origin, dir, 2.0 * range + 1.0).expect("the ray hits a surface");
            let err =
                ((hit[0] - q[0] as f64).powi(2) + (hit[1] - q[1] as f64).powi(2) + (hit[2] - q[2] as f64).powi(2))
                    .sqrt();
            // depth noise is relative (std `depth_noise_std` × depth): allow 5 σ
            if err <= 5.0 * noise * range + 0.01 {
                on_surface += 1;
            }
            if truth.class == labels[j] {
                same_class += 1;
            }
        }
        let m = valid.len() as f64;
        assert!(
            on_surface as f64 > 0.99 * m,
            "frame {i}: {on_surface} of {m} points within 5 σ of the surface along their ray"
        );
        assert!(same_class as f64 > 0.97 * m, "frame {i}: {same_class} of {m} labels match the surface's class");
    }
}

#[test]
fn stride_and_invalid_depth() {
    let world = common::world();
    let frame = world.camera(1);
    let seg = truth_segmentation(&frame);
    let mut depth = frame.rgbd.depth.clone();
    depth[0] = -1.0;
    depth[2] = f32::NAN;
    let full = backproject(&seg, &depth, intrinsics(&frame), frame.rgbd.camera_to_world, 1).unwrap();
    let strided = backproject(&seg, &depth, intrinsics(&frame), frame.rgbd.camera_to_world, 4).unwrap();
    let expected = (0..frame.rgbd.height)
        .step_by(4)
        .flat_map(|v| (0..frame.rgbd.width).step_by(4).map(move |u| (u, v)))
        .filter(|&(u, v)| {
            let d = depth[v * frame.rgbd.width + u];
            d.is_finite() && d > 0.0
        })
        .count();
    assert_eq!(strided.len(), expected);
    assert!(strided.len() < full.len() / 10);
    assert!(full.points.iter().all(|p| p[2] > 0.0 && p[2].is_finite()));

    assert_eq!(
        backproject(&seg, &depth[1..], intrinsics(&frame), frame.rgbd.camera_to_world, 1).unwrap_err(),
        BackprojectError::DepthSize {
            got: depth.len() - 1,
            expected: depth.len(),
            width: frame.rgbd.width,
            height: frame.rgbd.height
        }
    );
    assert_eq!(
        backproject(&seg, &depth, intrinsics(&frame), frame.rgbd.camera_to_world, 0).unwrap_err(),
        BackprojectError::ZeroStride
    );
}

#[test]
fn model_segmentation_to_scan() {
    if !common::runtime_available("model_segmentation_to_scan") {
        return;
    }
    let world = common::world();
    let frame = world.camera(2);
    let mut segmenter = Segmenter::load(&common::model_path(), 2).expect("load the committed model");
    let seg = segmenter.segment(&frame.rgbd.rgb, frame.rgbd.width, frame.rgbd.height).expect("segment");
    let scan = backproject(&seg, &frame.rgbd.depth, intrinsics(&frame), frame.rgbd.camera_to_world, 2).unwrap();
    let labels = scan.labels.as_ref().unwrap();
    assert_eq!(labels.len(), scan.len());
    assert!(scan.len() > 1000);
    assert!(labels.iter().all(|&c| (c as usize) < CLASSES));
    assert!(scan.field(TRAVERSABILITY).unwrap().iter().all(|t| (0.0..=1.0).contains(t)));
    // a trained model agrees with the truth on most pixels with depth
    let agree = (0..frame.rgbd.width * frame.rgbd.height)
        .filter(|&k| frame.rgbd.depth[k] > 0.0 && seg.classes[k] == frame.truth_class[k])
        .count();
    let valid = frame.rgbd.depth.iter().filter(|&&d| d > 0.0).count();
    assert!(agree as f64 > 0.5 * valid as f64, "pixel accuracy {agree}/{valid}");
}
