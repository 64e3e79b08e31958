# SemanticKITTI sequence 08 (the 10 shared scans) for the MultiLayerMapping
# executables (kitti_node's LiDAR mode): MultiLayerMapping's KITTI settings
# (reference-behaviour.md section 2.4: max_range 15, free_resolution 10,
# prior 0.001, block_depth 3) and no `layers:`, so each executable builds the
# original's layer set. The "network" traversability is derived from the
# predicted classes with the SemanticKITTI traversable set.
format: semantickitti
dir: ../../../shared/data/semantickitti/sequences/08
topic: /semantic_map
num_class: 20
scan_num: 10
max_range: 15
min_z: 0
max_z: 4.3
ds_resolution: 0.1
free_resolution: 10.0
prior: 0.001
block_depth: 3
input_label_prefix: predictions/
gt_label_prefix: labels/
label_set: semantickitti
traversability_from_labels: true
seed: 1
