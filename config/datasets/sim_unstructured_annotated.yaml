# The labelled toy scans of BKISemanticMapping (12 ASCII PCDs, classes 1..3).
# `dir` is relative to this file: the shared data folder beside the checkout.
format: pcd
dir: ../../../shared/data/la3dm-sim/sim_unstructured_annotated
prefix: sim_unstructured_annotated
resolution: 0.1
num_class: 4
free_resolution: 0.5
ds_resolution: 0.1
scan_num: 12
max_range: 8
min_z: 0
max_z: 4.3
