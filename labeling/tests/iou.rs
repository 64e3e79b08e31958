//! IoU counts only pixels known in both images, pooled over frames.

use mlmap_labeling::TraversabilityIou;

#[test]
fn iou_pools_frames_and_ignores_unknown_pixels() {
    let mut iou = TraversabilityIou::new();
    // Frame 1: truth 1 1 0 0 255, prediction 1 0 0 1 1.
    iou.add_frame(&[1, 0, 0, 1, 1], &[1, 1, 0, 0, 255]).unwrap();
    // Frame 2: truth 1 0, prediction 1 255.
    iou.add_frame(&[1, 255], &[1, 0]).unwrap();
    // Known in both: (t,p) = (1,1) ×2, (1,0), (0,0), (0,1).
    assert_eq!(iou.confusion(), [[1, 1], [1, 2]]);
    assert_eq!(iou.evaluated_pixels(), 5);
    // Traversable: TP 2, FN 1, FP 1 → 2/4. Untraversable: TP 1, FN 1, FP 1 → 1/3.
    assert!((iou.traversable_iou().unwrap() - 0.5).abs() < 1e-12);
    assert!((iou.untraversable_iou().unwrap() - 1.0 / 3.0).abs() < 1e-12);
    assert!((iou.mean_iou().unwrap() - (0.5 + 1.0 / 3.0) / 2.0).abs() < 1e-12);
    assert!((iou.pixel_accuracy().unwrap() - 0.6).abs() < 1e-12);
}

#[test]
fn empty_or_single_class_and_bad_sizes() {
    let mut iou = TraversabilityIou::new();
    assert_eq!(iou.mean_iou(), None);
    iou.add_frame(&[1, 1], &[1, 1]).unwrap();
    assert_eq!(iou.traversable_iou(), Some(1.0));
    assert_eq!(iou.untraversable_iou(), None);
    assert_eq!(iou.mean_iou(), Some(1.0));
    assert!(iou.add_frame(&[1], &[1, 0]).is_err());
}
