# MultiLayerMapping's simulated structured world, long-term run (15 binary PCDs
# sim_structured_long_term_<i>.pcd, world frame, VIEWPOINT = sensor), values of
# its config (reference-behaviour.md section 2.4). The data is not in the shared
# folder: set `dir` to MultiLayerMapping's data/sim_structured_long_term.
format: pcd
prefix: sim_structured_long_term
scan_num: 15
max_range: 8
min_z: 0
max_z: 4.3
original_size: true
predict: false
