//! `bgkoctomap_semantics_node`: MultiLayerMapping's static node, PCD scans
//! `dir/prefix_<i>.pcd` in the world frame, publishing `/semantic_map`,
//! `/semantic_traversability_map` and the input scans on `/point_cloud`; see
//! [`mlmap_nodes::dataset_node`].

use mlmap::original::Executable;

fn main() {
    mlmap_nodes::run_node("bgkoctomap_static_node", || {
        mlmap_nodes::dataset_node::run("pcd", Executable::SemanticsStatic)
    });
}
