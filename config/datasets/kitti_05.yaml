# MultiLayerMapping's kitti_05 settings (reference-behaviour.md section 2.4) for
# a KITTI camera sequence in its layout (format: kitti: CameraTrajectory.txt,
# depth_img/, semantic_seg/, test_results/ for traversability). The original
# sets no intrinsics, so its code defaults hold (fx = fy = 707.0912, cx 601.8873,
# cy 183.1104). Set `dir` to the sequence (the original's points at its author's disk).
format: kitti
num_class: 20
depth_scaling: 2000
topic: /semantic_map
traversability_img_folder: test_results/
scan_num: 805
max_range: 15
min_z: 0
max_z: 4.3
original_size: true
predict: false
ds_resolution: 0.1
free_resolution: 10.0
prior: 0.001
block_depth: 3
label_set: cityscapes
