# SemanticKITTI sequence 08 (10 scans) mapped with semantic and traversability
# layers, MultiLayerMapping settings (res 0.1, free_resolution 10, max_range 15).
# The "network" traversability is derived from the predicted classes with the
# SemanticKITTI traversable set (road, parking, sidewalk, other-ground, terrain).
format: semantickitti
dir: ../../../shared/data/semantickitti/sequences/08
resolution: 0.1
block_depth: 3
num_class: 20
free_resolution: 10
ds_resolution: 0.1
max_range: 15
prior: 0.001
prior_A: 0.001
prior_B: 0.001
scan_num: 10
input_label_prefix: predictions/
gt_label_prefix: labels/
label_set: semantickitti
traversability_from_labels: true
seed: 1
layers:
  - type: semantic
  - type: traversability
    name: traversability
    sources: [network]
  - type: traversability
    name: semantic_traversability
    sources:
      - network
      - {source: semantic, layer: semantic, label_set: semantickitti, coupling: sample}
