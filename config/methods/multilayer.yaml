# The paper's multilayer mapper: MultiLayerMapping's values (sf2 10, ell 0.3,
# priors 0.001, res 0.1, block_depth 3, free_resolution 10, max_range 15) and
# its layers: semantics, traversability from the network only, semantic-
# traversability (network + pseudo-measurements sampled from the semantic
# posterior, the paper's Algorithm 1, class sets from the dataset's label set),
# and a Gaussian friction layer fed by the scans' `friction` field.
resolution: 0.1
block_depth: 3
sf2: 10.0
ell: 0.3
free_resolution: 10.0
ds_resolution: 0.1
max_range: 15
prior: 0.001
prior_A: 0.001
prior_B: 0.001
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
      - {source: semantic, layer: semantic, coupling: sample}
  - type: gaussian
    name: friction
    field: friction
    mu0: 0.5
    lambda: 1.0
    sigma2: 0.0025
