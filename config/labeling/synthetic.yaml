# Self-supervised traversability labelling, the built-in synthetic world (mlmap label).
# The critical values are the world's robot limits (config/datasets/synthetic.yaml,
# `synthetic.robot`), not fitted to the evaluation:
#   θ_crit = robot.max_slope_rad (0.5 rad), h_crit = robot.max_step_m (0.12 m),
#   step windows = robot.step_window_m (0.15 m, the footprint that straddles a step).
# The world has no roughness limit: ρ_crit is set well above the LiDAR noise
# (range_noise_std 0.02 m) so that it only fires on clutter.
# With `zero_if_any_critical: true` (the paper's rule) and `threshold: 0.0` a cell is
# traversable exactly when no characteristic reaches its critical value, which is how
# the world's exact ground truth is defined.

elevation_map:
  resolution: 0.1              # m
  length_in_x: 80.0            # m, covers the 56 m × 48 m scene from any frame
  length_in_y: 80.0            # m
  robot_centric: false         # mlmap label centres each map itself (see src/label.rs)
  min_variance: 1.0e-4         # m²
  max_variance: 1.0e4          # m²
  mahalanobis_distance_threshold: 2.5
  multi_height_noise: 2.0e-5   # m²
  sensor_processor:
    type: laser
    min_radius: 0.02           # m, the simulated range noise std
    beam_angle: 0.0            # rad, the simulated beams have no lateral spread
    beam_constant: 0.0         # m

traversability:
  surface_normals:
    radius: 0.25               # m; the plane fit needs cells from two LiDAR rings, a
                               # 0.15 m radius often fits a single ring (degenerate plane)
  slope:
    critical_value: 0.5        # θ_crit = robot.max_slope_rad
  step:
    first_window_radius: 0.15  # m, robot.step_window_m
    second_window_radius: 0.15 # m
    critical_value: 0.12       # h_crit = robot.max_step_m
    critical_cell_number: 4
  roughness:
    estimation_radius: 0.15    # m
    critical_value: 0.1        # ρ_crit, m (no limit in the world; 5× the range noise)
  weights:
    slope: 0.3333333333333333
    step: 0.3333333333333333
    roughness: 0.3333333333333333
  threshold: 0.0
  zero_if_any_critical: true   # the paper's "score 0 if any characteristic is critical"

projection:
  max_height_difference: null  # like the original: no height check
  unknown_as_untraversable: false
