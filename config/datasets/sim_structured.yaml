# LA3DM's simulated structured world (12 binary PCDs, world frame, VIEWPOINT =
# sensor). LA3DM's copy uses max_range 8 (MultiLayerMapping's copy says 4).
format: pcd
dir: ../../../shared/data/la3dm-sim/sim_structured
prefix: sim_structured
scan_num: 12
max_range: 8
min_z: 0
max_z: 4.3
original_size: false
