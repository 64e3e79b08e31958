//! The owned tree handle and the operations every tree kind shares: construction, size,
//! setting and searching occupancy, and the inner-node bookkeeping.

use std::fmt;
use std::marker::PhantomData;
use std::pin::Pin;

use cxx::UniquePtr;

use crate::error::Error;
use crate::ffi;
use crate::kind::{Colored, Occupancy, TreeKind};

/// An `octomap::OcTree`: occupancy only.
pub type OcTree = Tree<Occupancy>;

/// An `octomap::ColorOcTree`: occupancy plus an RGB colour per node.
pub type ColorOcTree = Tree<Colored>;

/// An owned liboctomap occupancy octree of kind `K` (use the aliases [`OcTree`] and
/// [`ColorOcTree`]). Occupancy is stored as log-odds per node; leaves may sit at any
/// depth from 0 (the root, a cube 2^16 voxels wide) to 16 (one voxel).
pub struct Tree<K: TreeKind> {
    native: UniquePtr<ffi::Tree>,
    /// Leaves changed through lazy updates since inner nodes were last recomputed. Inner
    /// nodes matter for `.ot` files and pruning, so those refresh them first.
    inner_nodes_stale: bool,
    kind: PhantomData<K>,
}

impl<K: TreeKind> Tree<K> {
    /// An empty tree whose finest voxels are `resolution` metres wide. Uses OctoMap's
    /// default sensor model (see [`SensorModel`](crate::SensorModel)).
    pub fn new(resolution: f64) -> Result<Self, Error> {
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(Error::InvalidResolution(resolution));
        }
        Ok(Self::from_native(ffi::new_tree(resolution, K::COLORED)))
    }

    /// Wraps a handle from the bridge; the caller asked C++ for a tree of kind `K`.
    pub(crate) fn from_native(native: UniquePtr<ffi::Tree>) -> Self {
        assert!(!native.is_null(), "liboctomap returned no tree");
        assert_eq!(ffi::is_colored(&native), K::COLORED, "tree kind mismatch across the bridge");
        Tree { native, inner_nodes_stale: false, kind: PhantomData }
    }

    pub(crate) fn native(&self) -> &ffi::Tree {
        &self.native
    }

    pub(crate) fn native_mut(&mut self) -> Pin<&mut ffi::Tree> {
        self.native.pin_mut()
    }

    pub(crate) fn mark_inner_nodes_stale(&mut self) {
        self.inner_nodes_stale = true;
    }

    /// Edge length of the finest voxels, in metres.
    pub fn resolution(&self) -> f64 {
        ffi::resolution(&self.native)
    }

    /// Number of nodes, inner nodes and leaves together (liboctomap's `size()`).
    pub fn size(&self) -> usize {
        ffi::node_count(&self.native)
    }

    /// Number of leaves (traverses the tree).
    pub fn num_leaves(&self) -> usize {
        ffi::leaf_count(&self.native)
    }

    /// Bytes liboctomap uses for the tree (its `memoryUsage()` estimate).
    pub fn memory_usage(&self) -> usize {
        ffi::memory_usage(&self.native)
    }

    /// Sets the voxel containing `(x, y, z)` to `log_odds`, creating it (and expanding a
    /// pruned ancestor) if needed. OctoMap clamps the value to the sensor model's
    /// clamping thresholds. Inner nodes are refreshed later, by
    /// [`update_inner_occupancy`](Self::update_inner_occupancy) or by the operations that
    /// need them, which keeps bulk loading fast.
    pub fn set_node_log_odds(&mut self, x: f64, y: f64, z: f64, log_odds: f32) -> Result<(), Error> {
        if !log_odds.is_finite() {
            return Err(Error::InvalidLogOdds(log_odds));
        }
        // liboctomap turns coordinates into keys with an int cast, undefined for NaN.
        let addressable = x.is_finite()
            && y.is_finite()
            && z.is_finite()
            && ffi::set_node_log_odds(self.native_mut(), x, y, z, log_odds);
        if !addressable {
            return Err(Error::OutOfBounds { x, y, z });
        }
        self.inner_nodes_stale = true;
        Ok(())
    }

    /// Recomputes every inner node from its children (maximum occupancy; for a
    /// [`ColorOcTree`] also the average colour).
    pub fn update_inner_occupancy(&mut self) {
        ffi::update_inner_occupancy(self.native_mut());
        self.inner_nodes_stale = false;
    }

    /// Refreshes inner nodes only if some leaf changed lazily since the last refresh.
    pub(crate) fn refresh_inner_nodes(&mut self) {
        if self.inner_nodes_stale {
            self.update_inner_occupancy();
        }
    }

    /// Merges every group of eight identical leaves into their parent (lossless for
    /// occupancy; in a [`ColorOcTree`] the merged colour is the average, as in OctoMap).
    pub fn prune(&mut self) {
        self.refresh_inner_nodes();
        ffi::prune(self.native_mut());
    }

    /// Undoes pruning: a leaf at depth `d` becomes 8^(16 - d) voxels of the finest depth, so
    /// memory can grow enormously for a tree with large free leaves.
    pub fn expand(&mut self) {
        ffi::expand(self.native_mut());
    }

    /// Replaces every node's log-odds by the upper clamping threshold if it is occupied
    /// and by the lower one otherwise; what a `.bt` file can store.
    pub fn to_max_likelihood(&mut self) {
        ffi::to_max_likelihood(self.native_mut());
        // Stale inner nodes were converted from stale values; recompute them from the leaves.
        self.refresh_inner_nodes();
    }

    /// Occupancy probability of the node containing `(x, y, z)`, or `None` where the tree
    /// knows nothing (never observed, or outside the addressable volume).
    pub fn search(&self, x: f64, y: f64, z: f64) -> Option<f64> {
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            return None;
        }
        let mut occupancy = 0.0;
        ffi::search_occupancy(&self.native, x, y, z, &mut occupancy).then_some(occupancy)
    }
}

impl<K: TreeKind> fmt::Debug for Tree<K> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct(K::TYPE_NAME)
            .field("resolution", &self.resolution())
            .field("size", &self.size())
            .finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trees_can_move_to_another_thread() {
        fn assert_send<T: Send>() {}
        assert_send::<OcTree>();
        assert_send::<ColorOcTree>();
        let mut tree = OcTree::new(0.1).unwrap();
        tree.set_node_log_odds(0.05, 0.05, 0.05, 1.0).unwrap();
        let moved = std::thread::spawn(move || tree.num_leaves()).join().unwrap();
        assert_eq!(moved, 1);
    }

    #[test]
    fn debug_names_the_tree_type() {
        let tree = ColorOcTree::new(0.2).unwrap();
        assert_eq!(format!("{tree:?}"), "ColorOcTree { resolution: 0.2, size: 0, .. }");
    }
}
