//! mlmap-io: maps out to files and pictures, and OctoMap files in.
//!
//! - [`export`]: OctoMap `.bt`/`.ot` (OcTree, ColorOcTree in label-set or
//!   value colours), PLY of cell centres with each layer's fields, top-down PNG;
//! - [`render`]: top-down images and colour scales, shared with the ROS markers;
//! - [`figure`]: those images enlarged, with a legend and a metre scale bar;
//! - [`import`]: an OctoMap file as a ground-truth occupancy lattice.
//!
//! Used by the `mlmap` command and the ROS nodes; the map library itself
//! writes only its native `.mlmap` file.
//!
//! ```no_run
//! use mlmap_io::export::{export, ExportOptions, Format};
//! let map = mlmap::setup::load_map(std::path::Path::new("out/map.mlmap")).unwrap();
//! export(&map, Format::Ply, &ExportOptions::default(), std::path::Path::new("out/cells.ply")).unwrap();
//! ```
pub mod export;
pub mod figure;
pub mod import;
pub mod render;
