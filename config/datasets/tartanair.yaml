# The two shared TartanAir frames (RGB, z-depth .npy, NED poses); no labels.
# Points are back-projected from depth; the map frame is TartanAir's NED world
# (z down). Intrinsics of the 640x480 frames.
format: tartanair
dir: ../../../shared/data/tartanair
fx: 320
fy: 320
cx: 320
cy: 240
max_range: 15
