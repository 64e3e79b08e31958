# LA3DM's simulated unstructured world (12 binary PCDs).
format: pcd
dir: ../../../shared/data/la3dm-sim/sim_unstructured
prefix: sim_unstructured
scan_num: 12
max_range: 8
min_z: 0
max_z: 4.3
original_size: false
