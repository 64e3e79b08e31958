# MultiLayerMapping's Cassie settings (reference-behaviour.md section 2.4):
# live labelled clouds through cassie_node, NCLT-style 14 classes.
num_class: 14
topic: /semantic_map
scan_num: 12
max_range: 15
min_z: 0
max_z: 4.3
original_size: true
predict: false
ds_resolution: 0.1
free_resolution: 10.0
prior: 0.001
block_depth: 3
label_set: nclt
