//! Safe Rust access to Debian's liboctomap 1.9, through a small [`cxx`] bridge.
//!
//! mlmap uses OctoMap for three things: loading OctoMap ground truth (`.bt` files such as
//! the la3dm simulations' `map.bt`), running OctoMap's own ray casting
//! (`insertPointCloud`) as the baseline mapper, and saving maps that OctoMap's tools and
//! viewers open. This crate exposes just that: [`OcTree`] and [`ColorOcTree`] with
//! setting and searching occupancy, inserting a scan, listing leaves, pruning, OctoMap's
//! sensor model, and `.bt` / `.ot` reading and writing, of files or of their bodies in
//! memory (the `data` of an `octomap_msgs/Octomap` message). Files are read and checked in
//! Rust before liboctomap parses them, so a missing, truncated or corrupt file is an
//! [`Error`] naming the path, never a crash. liboctomap prints progress messages to
//! stdout and stderr; nothing here depends on them.
//!
//! Building needs liboctomap-dev and pkg-config (`apt-get install liboctomap-dev
//! pkg-config`).
//!
//! ```
//! use octomap_bridge::{AnyTree, OcTree};
//!
//! let mut tree = OcTree::new(0.1)?;
//! // One ray from the origin to a point 1 m ahead along x.
//! tree.insert_point_cloud(&[[1.05, 0.05, 0.05]], [0.05, 0.05, 0.05], None)?;
//! assert!(tree.search(1.05, 0.05, 0.05).unwrap() > 0.5); // the ray ended here: occupied
//! assert!(tree.search(0.55, 0.05, 0.05).unwrap() < 0.5); // it passed here: free
//! assert_eq!(tree.search(0.05, 2.0, 0.05), None); // never observed
//!
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("map.ot");
//! tree.write_ot(&path)?;
//! let AnyTree::OcTree(loaded) = AnyTree::read_ot(&path)? else {
//!     panic!("wrote an OcTree");
//! };
//! assert_eq!(loaded.leaves()?, tree.leaves()?);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod color;
mod error;
mod ffi;
mod file_body;
mod file_header;
mod kind;
mod leaf;
mod point_cloud;
mod read;
mod sensor_model;
mod tree;
mod write;

pub use error::Error;
pub use kind::{Colored, Occupancy, TreeKind};
pub use leaf::Leaf;
pub use read::AnyTree;
pub use sensor_model::SensorModel;
pub use tree::{ColorOcTree, OcTree, Tree};
