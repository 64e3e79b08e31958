//! `tartanair_node`: maps TartanAir trajectories (the original's layout or raw
//! TartanAir; labels from label folders or from the network with `model`) from
//! the private parameters, publishing markers and `/rgb_image`; see
//! [`mlmap_nodes::dataset_node`].

use mlmap::original::Executable;

fn main() {
    mlmap_nodes::run_node("tartanair_node", || mlmap_nodes::dataset_node::run("tartanair", Executable::TartanAir));
}
