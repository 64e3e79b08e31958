# MultiLayerMapping's tartanair_abandonedfactory_easyp000 settings
# (reference-behaviour.md section 2.4) for a TartanAir trajectory in the layout
# of the original tartanair_node (datasets/src/tartanair.rs): pose_left.txt (NED
# poses), depth_left/NNNNNN_left_depth.png (uint16, metres x depth_scaling),
# image_left/, semantics in seg_left/ (the original's default, not set here)
# (class = value + 1; values 8 and 255 dropped), traversability in
# traversability_gt/ (8 dropped); frames 2..=scan_num, in the original's z-up
# world. Set `dir` to the trajectory (abandonedfactory/Easy/P000).
# No label_set: the classes are raw segmentation ids + 1, and the built-in
# `tartanair` set numbers the network's train ids 0..29.
format: tartanair
tartanair_layout: original
num_class: 256
fx: 320
fy: 320
cx: 320
cy: 240
depth_scaling: 2000
traversability_img_folder: traversability_gt/
topic: /semantic_map
scan_num: 2000
max_range: 15
min_z: 0
max_z: 4.3
original_size: true
predict: false
ds_resolution: 0.1
free_resolution: 10.0
prior: 0.001
block_depth: 3
