# One occupancy layer at LA3DM's BGKOctoMap settings with dense free space:
# every beam clears the cells within the kernel's reach along its whole
# length up to one cell short of its return (`free_space: dense`), instead of
# samples every free_resolution. Evidence per metre of beam is
# 1/free_resolution, the density the point samples had.
resolution: 0.1
block_depth: 3
sf2: 1.0
ell: 0.2
free_resolution: 0.5
free_space: dense
ds_resolution: 0.1
free_thresh: 0.3
occupied_thresh: 0.7
var_thresh: 100.0
prior_A: 0.001
prior_B: 0.001
layers:
  - type: occupancy
