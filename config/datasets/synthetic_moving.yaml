# The built-in synthetic world (sim/) with moving objects: the default world of
# config/datasets/synthetic.yaml plus 6 cars driving along the street and 8
# pedestrians on the sidewalks (every third crossing the street), on seeded
# paths. They are seen in some frames and gone from those places by the last,
# so `mlmap eval occupancy --truth config/datasets/synthetic_moving.yaml`
# counts the ghost cells a map keeps of them. No files are read; every value
# but `moving.cars` and `moving.pedestrians` is the default.
format: synthetic
label_set: synthetic         # config/labels/synthetic.yaml (built in)
num_class: 14                 # classes 0 (free) .. 13 (stairs)
scan_num: 20                  # frames along the trajectory (same as synthetic.scans)
synthetic:
  seed: 7                     # seeds layout jitter, sensor noise and network errors
  size: [56.0, 48.0]          # scene extent along x (the road) and y, metres, centred on the origin
  scans: 20                   # frames along the trajectory
  lidar:                      # spinning multi-beam LiDAR (sensor frame: x forward, y left, z up)
    beams: 32
    azimuth_steps: 1024       # firings per revolution
    fov_up_deg: 15.0
    fov_down_deg: -25.0
    max_range: 35.0           # m; farther surfaces give no return
    range_noise_std: 0.02     # m, Gaussian along the beam
    mount_height: 1.0         # m above the ground under the robot
  camera:                     # pinhole RGB-D camera on the LiDAR (optical frame: x right, y down, z forward)
    width: 256
    height: 192
    fx: 160.0
    fy: 160.0
    cx: 127.5
    cy: 95.5
    depth_noise_std: 0.01     # depth noise std at 1 m, growing linearly with depth (m per m)
    max_depth: 40.0           # m; farther pixels have depth 0 and no label
    pitch_down_deg: 8.0       # downward tilt of the optical axis
    offset: [0.05, 0.0, -0.15]  # camera centre in the LiDAR frame, m
  network:                    # simulated segmentation network
    semantic_accuracy: 0.8    # realised share of points/pixels with the right class, per frame
    traversability_accuracy: 0.85
    blob_scale_m: 2.0         # size of spatially correlated error blobs
    range_error_growth: 0.04  # error-score rise per metre of range (blob std units)
    boundary_width_m: 0.3     # points this close to another class may take it
    friction_noise_std: 0.05  # Gaussian noise of friction measurements
    persistent_error_share: 0.3  # share of the error blobs repeated in every frame
  robot:                      # limits behind the exact traversability ground truth
    max_slope_rad: 0.5        # steepest climbable slope (about 29 degrees)
    max_step_m: 0.12          # highest climbable step (curbs are 0.15 m, stair risers 0.1 m)
    step_window_m: 0.15       # ground this close to a too-high step is untraversable
  moving:                     # objects moving during the run (none by default); sim/src/traffic.rs
    cars: 6                   # 4.2 x 1.8 x 1.5 m boxes on the street's one-way lane, driving towards -x
    pedestrians: 8            # 0.5 x 0.5 x 1.75 m boxes; returns of both have the class car
    car_speed: 6.0            # m/s, each car within +-10 %
    pedestrian_speed: 1.4     # m/s, each pedestrian within +-20 %
    frame_interval_s: 1.0     # s from one frame to the next
    seed_offset: 0            # added to synthetic.seed for the objects only: other traffic, same world
