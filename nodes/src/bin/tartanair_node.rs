//! `tartanair_node`: maps TartanAir trajectories (image_left/, depth_left/*.npy, pose_left.txt; labels from label folders or from the network with `model`)
//! from the private parameters, publishing markers after every scan; see
//! [`mlmap_nodes::dataset_node`].

fn main() {
    mlmap_nodes::run_node("tartanair_node", || mlmap_nodes::dataset_node::run("tartanair"));
}
