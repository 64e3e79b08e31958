# LA3DM (RobustFieldAutonomyLab/la3dm) BGKOctoMap occupancy parameters,
# original names and values, with one occupancy layer.
resolution: 0.1
block_depth: 3
sf2: 1.0
ell: 0.2
free_resolution: 0.5
ds_resolution: 0.1
free_thresh: 0.3
occupied_thresh: 0.7
var_thresh: 100.0
prior_A: 0.001
prior_B: 0.001
layers:
  - type: occupancy
