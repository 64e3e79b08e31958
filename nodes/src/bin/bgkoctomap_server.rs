//! `bgkoctomap_server`: LA3DM's name of its occupancy server, for launch
//! files with `type="bgkoctomap_server"`; see [`mlmap_nodes::occupancy_server`].

fn main() {
    mlmap_nodes::run_node("bgkoctomap_server", mlmap_nodes::occupancy_server::run);
}
