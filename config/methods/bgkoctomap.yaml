# MultiLayerMapping's bgkoctomap method parameters (the semantic / multilayer
# node), original names and values. The original has `free_thresh: free_thresh`
# (a string; roscpp falls back to 0.3, written here). free_thresh,
# occupied_thresh and var_thresh do not affect the semantic layer.
topic: /occupied_cells_vis_array
resolution: 0.1
block_depth: 3
sf2: 10.0
ell: 0.3
free_resolution: 0.5
ds_resolution: 0.1
free_thresh: 0.3
occupied_thresh: 0.7
var_thresh: 1000.0
prior_A: 0.001
prior_B: 0.001
