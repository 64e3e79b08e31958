# SemanticKITTI sequence 08, first 10 scans, with the S-BKI settings measured in
# ../shared/spec/reference-benchmarks.md (res 0.3, ds 0.1, free_resolution 100:
# practically no free-space carving). Input labels: a network's predictions.
format: semantickitti
dir: ../../../shared/data/semantickitti/sequences/08
resolution: 0.3
num_class: 20
free_resolution: 100
ds_resolution: 0.1
scan_num: 10
max_range: -1
input_data_prefix: velodyne/
input_label_prefix: predictions/
lidar_pose_file: poses.txt
gt_label_prefix: labels/
label_set: semantickitti
