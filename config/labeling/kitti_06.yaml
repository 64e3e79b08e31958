# Self-supervised traversability labelling, KITTI odometry sequence 06.
# Filter parameters: the kitti_06 filter config of ganlumomo/traversability_labeling_ws;
# elevation map: its KITTI elevation-mapping config (reference-behaviour.md §6).

elevation_map:
  resolution: 0.2              # m
  length_in_x: 80.0            # m
  length_in_y: 80.0            # m
  robot_centric: true          # the map follows the camera, axes stay aligned with `map`
  min_variance: 1.0e-4         # m²
  max_variance: 1.0e4          # m²
  mahalanobis_distance_threshold: 2.5
  multi_height_noise: 2.0e-5   # m²
  sensor_processor:
    type: laser
    min_radius: 0.018          # m, std along the beam
    beam_angle: 0.0006         # rad, growth of the lateral std with range
    beam_constant: 0.0015      # m, lateral std at zero range

traversability:
  surface_normals:
    radius: 0.3                # m
  slope:
    critical_value: 0.8        # θ_crit, rad
  step:
    first_window_radius: 0.3   # m
    second_window_radius: 0.3  # m
    critical_value: 0.2        # h_crit, m
    critical_cell_number: 4
  roughness:
    estimation_radius: 0.5     # m
    critical_value: 0.08        # ρ_crit, m
  weights:
    slope: 0.3333333333333333
    step: 0.3333333333333333
    roughness: 0.3333333333333333
  threshold: 0.5
  zero_if_any_critical: false  # true = the paper's "score 0 if any characteristic is critical"

projection:
  max_height_difference: null  # original: no height check
  unknown_as_untraversable: false  # original writes 0 for unlabelled pixels; here 255
