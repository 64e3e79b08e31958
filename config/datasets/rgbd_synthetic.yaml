# The camera frames `mlmap demo` writes (DIR/frames/, here the default
# `mlmap demo --out demo_out` run from the repository root) as an RGB-D dataset
# (`format: rgbd`, datasets/src/rgbd.rs): rgb/NNNNNN.png, depth/NNNNNN.npy
# (float32 metres along the optical axis), poses.txt (optical frame -> world,
# row-major 3x4 per line), optional semantic/ and traversability/ label PNGs.
# The demo also writes DIR/frames/dataset.yaml, the same file with `dir: .`.
#
# `model` labels every RGB frame with the ONNX network (src/segmented.rs) and
# back-projects it with the depth, the intrinsics below and the pose; the label
# folders then serve as ground truth (`mlmap eval points`). Without `model` the
# label folders (the world's exact truth) are the input labels.
format: rgbd
dir: ../../demo_out/frames
fx: 160.0                     # the synthetic camera (synthetic.camera in synthetic.yaml)
fy: 160.0
cx: 127.5
cy: 95.5
label_set: synthetic
num_class: 14
semantic_img_folder: semantic
traversability_img_folder: traversability
model: ../../models/mtl_tiny.onnx
model_threads: 0              # onnxruntime intra-op threads (0 = its default)
stride: 1                     # back-project every pixel
