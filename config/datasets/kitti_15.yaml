# MultiLayerMapping's kitti_15 settings (reference-behaviour.md section 2.4) for
# a KITTI camera sequence in its layout (format: kitti: CameraTrajectory.txt,
# depth_img/, semantic_seg/, traversability/). Set `dir` to the sequence.
format: kitti
num_class: 20
depth_scaling: 2000
topic: /semantic_map
fx: 718.856
fy: 718.856
cx: 607.1928
cy: 185.2157
traversability_img_folder: traversability/
scan_num: 100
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
