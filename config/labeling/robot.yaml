# Self-supervised traversability labelling, generic robot (the original's default).
# Filter parameters: robot_filter_parameter.yaml of ganlumomo/traversability_labeling_ws
# (reference-behaviour.md §6). The original ships no elevation-map config for it; the map
# below (20 m × 20 m, 0.1 m, perfect sensor) is this crate's choice.
# Caution: these radii were written for a finer map. At 0.1 m cells a radius of 0.04-0.05 m
# reaches only the cell itself, so every normal is +z, every step 0 and every roughness 0:
# all known cells come out traversable. Lower `resolution` to about 0.02 m to use them as meant.

elevation_map:
  resolution: 0.1              # m
  length_in_x: 20.0            # m
  length_in_y: 20.0            # m
  robot_centric: true          # the map follows the sensor, axes stay aligned with `map`
  min_variance: 1.0e-4         # m²
  max_variance: 1.0e4          # m²
  mahalanobis_distance_threshold: 2.5
  multi_height_noise: 2.0e-5   # m²
  sensor_processor:
    type: perfect

traversability:
  surface_normals:
    radius: 0.05                # m
  slope:
    critical_value: 1.0        # θ_crit, rad
  step:
    first_window_radius: 0.04   # m
    second_window_radius: 0.04  # m
    critical_value: 0.12        # h_crit, m
    critical_cell_number: 4
  roughness:
    estimation_radius: 0.05     # m
    critical_value: 0.05        # ρ_crit, m
  weights:
    slope: 0.3333333333333333
    step: 0.3333333333333333
    roughness: 0.3333333333333333
  threshold: 0.5
  zero_if_any_critical: false  # true = the paper's "score 0 if any characteristic is critical"

projection:
  max_height_difference: null  # original: no height check
  unknown_as_untraversable: false  # original writes 0 for unlabelled pixels; here 255
