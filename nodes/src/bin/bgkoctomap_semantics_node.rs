//! `bgkoctomap_semantics_node`: maps PCD scans `dir/prefix_<i>.pcd` in the world frame (the static node of MultiLayerMapping)
//! from the private parameters, publishing markers after every scan; see
//! [`mlmap_nodes::dataset_node`].

fn main() {
    mlmap_nodes::run_node("bgkoctomap_semantics_node", || mlmap_nodes::dataset_node::run("pcd"));
}
