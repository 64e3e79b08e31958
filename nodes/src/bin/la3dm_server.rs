//! `la3dm_server`: LA3DM's occupancy server; see [`mlmap_nodes::occupancy_server`].

fn main() {
    mlmap_nodes::run_node("la3dm_server", mlmap_nodes::occupancy_server::run);
}
