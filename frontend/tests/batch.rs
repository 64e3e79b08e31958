//! A batch of images through the network gives what one image at a time gives.

mod common;

use mlmap_frontend::{Segmenter, SegmenterError};

#[test]
fn a_batch_equals_single_images() {
    if !common::runtime_available("a_batch_equals_single_images") {
        return;
    }
    let world = common::world();
    let frames: Vec<_> = [1, 7, 13].iter().map(|&i| world.camera(i)).collect();
    let (w, h) = (frames[0].rgbd.width, frames[0].rgbd.height);
    let mut segmenter = Segmenter::load(&common::model_path(), 2).unwrap();
    let images: Vec<&[u8]> = frames.iter().map(|f| f.rgbd.rgb.as_slice()).collect();
    let batch = segmenter.segment_batch(&images, w, h).unwrap();
    assert_eq!(batch.len(), 3);
    for (f, b) in frames.iter().zip(&batch) {
        let one = segmenter.segment(&f.rgbd.rgb, w, h).unwrap();
        let same = one.classes.iter().zip(&b.classes).filter(|(a, b)| a == b).count();
        // Batched kernels may round differently; ties aside the labels agree.
        assert!(same as f64 >= 0.999 * one.classes.len() as f64, "{same} of {}", one.classes.len());
        let diff = one.traversable_probability.iter().zip(&b.traversable_probability).map(|(a, b)| (a - b).abs());
        assert!(diff.fold(0.0f32, f32::max) < 1e-4);
    }
    assert_ne!(batch[0].classes, batch[1].classes, "different images, different labels");
    let short = vec![0u8; 10];
    assert!(matches!(
        segmenter.segment_batch(&[&frames[0].rgbd.rgb, &short], w, h),
        Err(SegmenterError::InputSize { .. })
    ));
}
