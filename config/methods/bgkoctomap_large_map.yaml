# LA3DM's BGKOctoMap parameters for its server on large maps (the original's
# bgkoctomap_large_map.yaml values), one occupancy layer. la3dm_server.launch
# loads <method>_large_map.yaml, as the original does.
topic: /occupied_cells_vis_array
resolution: 0.2
block_depth: 3
max_range: 30
original_size: true
min_z: -3.0
max_z: 3.0
sf2: 1.0
ell: 0.2
free_resolution: 0.2
ds_resolution: 0.1
free_thresh: 0.3
occupied_thresh: 0.7
var_thresh: 100.0
prior_A: 0.001
prior_B: 0.001
layers:
  - type: occupancy
