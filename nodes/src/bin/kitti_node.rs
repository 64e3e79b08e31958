//! `kitti_node`: maps KITTI odometry sequences (the SemanticKITTI layout: velodyne/, labels or predictions, poses.txt, calib.txt)
//! from the private parameters, publishing markers after every scan; see
//! [`mlmap_nodes::dataset_node`].

fn main() {
    mlmap_nodes::run_node("kitti_node", || mlmap_nodes::dataset_node::run("semantickitti"));
}
