# S-BKI (BKISemanticMapping) method parameters, original names and values.
# The original file has `free_thresh: free_thresh` (a string); roscpp then falls
# back to the code default 0.3, which is written here. The thresholds do not
# affect the semantic layer.
block_depth: 3
sf2: 10.0
ell: 0.3
prior: 0.001
var_thresh: 0.09
free_thresh: 0.3
occupied_thresh: 0.7
