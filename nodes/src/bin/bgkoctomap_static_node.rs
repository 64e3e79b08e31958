//! `bgkoctomap_static_node`: LA3DM's static node, occupancy from PCD scans
//! `dir/prefix_<i>.pcd`, publishing `/occupied_cells_vis_array` (`topic`) and
//! `/free_cells_vis_array` (`topic2`); see [`mlmap_nodes::dataset_node`].

use mlmap::original::Executable;

fn main() {
    mlmap_nodes::run_node("bgkoctomap_static_node", || mlmap_nodes::dataset_node::run("pcd", Executable::Occupancy));
}
