# MultiLayerMapping's tartanair_abandonedfactory_easyp001 settings
# (reference-behaviour.md section 2.4) for a TartanAir trajectory in the layout
# of the original tartanair_node (datasets/src/tartanair.rs): pose_left.txt (NED
# poses), depth_left/NNNNNN_left_depth.png (uint16, metres x depth_scaling),
# image_left/, semantics in semantic_pred/
# (class = value + 1; values 8 and 255 dropped), traversability in
# traversability_pred/ (8 dropped); frames 2..=scan_num, in the original's z-up
# world. Set `dir` to the trajectory (abandonedfactory/Easy/P001).
# No label_set: the classes are the network's predictions + 1, which the
# built-in `tartanair` set (train ids 0..29, no + 1) does not number.
format: tartanair
tartanair_layout: original
num_class: 256
fx: 320
fy: 320
cx: 320
cy: 240
depth_scaling: 2000
semantic_img_folder: semantic_pred/
traversability_img_folder: traversability_pred/
topic: /semantic_map
scan_num: 399
max_range: 15
min_z: 0
max_z: 4.3
original_size: true
predict: false
ds_resolution: 0.1
free_resolution: 10.0
prior: 0.001
block_depth: 3
