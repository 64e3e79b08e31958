//! mlmap-core: the storage, geometry and inference machinery of mlmap.
//!
//! It knows no particular layer: semantic, occupancy, traversability and
//! Gaussian layers live in their own plugin crates and implement [`Layer`].
pub mod scan;
pub mod transform;

pub use scan::Scan;
pub use transform::Transform;
