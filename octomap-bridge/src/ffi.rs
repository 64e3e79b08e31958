//! The raw cxx bridge to `include/octree_shim.h`. Private to the crate: everything here
//! trusts its caller (validated input, the right tree kind), which the safe types in the
//! other modules guarantee.

#[cxx::bridge(namespace = "octobridge")]
mod bridge {
    /// OctoMap's sensor model, as probabilities.
    struct SensorModelValues {
        prob_hit: f64,
        prob_miss: f64,
        clamping_thres_min: f64,
        clamping_thres_max: f64,
        occupancy_thres: f64,
    }

    unsafe extern "C++" {
        include!("octomap-bridge/include/octree_shim.h");

        type Tree;
        type LeafTable;

        fn new_tree(resolution: f64, colored: bool) -> UniquePtr<Tree>;
        fn is_colored(tree: &Tree) -> bool;

        fn resolution(tree: &Tree) -> f64;
        fn node_count(tree: &Tree) -> usize;
        fn leaf_count(tree: &Tree) -> usize;
        fn memory_usage(tree: &Tree) -> usize;

        fn set_node_log_odds(tree: Pin<&mut Tree>, x: f64, y: f64, z: f64, log_odds: f32) -> bool;
        fn set_node_color(tree: Pin<&mut Tree>, x: f64, y: f64, z: f64, r: u8, g: u8, b: u8) -> Result<bool>;
        fn update_inner_occupancy(tree: Pin<&mut Tree>);
        fn prune(tree: Pin<&mut Tree>);
        fn expand(tree: Pin<&mut Tree>);
        fn to_max_likelihood(tree: Pin<&mut Tree>);

        fn insert_point_cloud(
            tree: Pin<&mut Tree>,
            xyz: &[f32],
            origin_x: f64,
            origin_y: f64,
            origin_z: f64,
            max_range: f64,
        ) -> Result<()>;
        fn search_occupancy(tree: &Tree, x: f64, y: f64, z: f64, occupancy: &mut f64) -> bool;

        fn collect_leaves(tree: &Tree) -> Result<UniquePtr<LeafTable>>;
        fn centers(self: &LeafTable) -> &[f32];
        fn sizes(self: &LeafTable) -> &[f64];
        fn depths(self: &LeafTable) -> &[u8];
        fn log_odds(self: &LeafTable) -> &[f32];
        fn colors(self: &LeafTable) -> &[u8];

        fn sensor_model(tree: &Tree) -> SensorModelValues;
        fn set_prob_hit(tree: Pin<&mut Tree>, probability: f64);
        fn set_prob_miss(tree: Pin<&mut Tree>, probability: f64);
        fn set_clamping_thres_min(tree: Pin<&mut Tree>, probability: f64);
        fn set_clamping_thres_max(tree: Pin<&mut Tree>, probability: f64);
        fn set_occupancy_thres(tree: Pin<&mut Tree>, probability: f64);

        fn serialize_binary(tree: &Tree) -> Result<UniquePtr<CxxString>>;
        fn serialize_full(tree: &Tree) -> Result<UniquePtr<CxxString>>;
        fn serialize_binary_body(tree: &Tree) -> Result<UniquePtr<CxxString>>;
        fn serialize_full_body(tree: &Tree) -> Result<UniquePtr<CxxString>>;
        fn deserialize_binary(body: &[u8], resolution: f64, expected_nodes: usize) -> Result<UniquePtr<Tree>>;
        fn deserialize_full(
            body: &[u8],
            resolution: f64,
            colored: bool,
            expected_nodes: usize,
        ) -> Result<UniquePtr<Tree>>;
    }
}

pub(crate) use bridge::*;

// SAFETY: a liboctomap tree owns all of its nodes and keeps no thread-local or
// thread-affine state, so it may move to another thread. It is deliberately not `Sync`:
// nobody has audited liboctomap for concurrent calls on one tree.
unsafe impl Send for bridge::Tree {}
