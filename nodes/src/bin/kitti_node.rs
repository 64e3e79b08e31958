//! `kitti_node`: maps KITTI camera sequences in MultiLayerMapping's layout
//! (`format: kitti`: CameraTrajectory.txt, depth_img/, semantic_seg/), or,
//! with `format: semantickitti`, KITTI odometry LiDAR sequences, from the
//! private parameters, publishing markers; see [`mlmap_nodes::dataset_node`].

use mlmap::original::Executable;

fn main() {
    mlmap_nodes::run_node("kitti_node", || mlmap_nodes::dataset_node::run("kitti", Executable::Kitti));
}
