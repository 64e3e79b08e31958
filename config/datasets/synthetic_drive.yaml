# A 4.25 km drive along a 5 km synthetic street (the layout repeats its buildings,
# cars, poles and trees along x), 5,000 LiDAR frames 0.85 m apart: the long
# run of `mlmap bench` (per-scan time by tenth of the run, blocks, peak RSS,
# map-file save and load). No files are read.
format: synthetic
label_set: synthetic
num_class: 14
scan_num: 5000
synthetic:
  seed: 7
  size: [5000.0, 48.0]
  scans: 5000
