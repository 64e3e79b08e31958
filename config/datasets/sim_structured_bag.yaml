# LA3DM's simulated structured scene as its ROS bag: the 12 clouds of
# /selected_pc2_map (already in /map) with the sensor origins from
# /robot_pose (each pose comes about 40 ms after its cloud). Same values as
# sim_structured.yaml otherwise; la3dm_server.launch bag:= plays this bag.
format: rosbag
bag: ../../../shared/data/la3dm-sim/sim_structured/sim_structured.bag
cloud_topic: /selected_pc2_map
pose_topic: /robot_pose
pose_tolerance: 0.2
max_range: 8
min_z: 0
max_z: 4.3
original_size: false
