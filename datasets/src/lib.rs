//! mlmap-datasets: readers that turn files on disk into [`mlmap_core::Scan`]s.
//!
//! Each reader yields scans by index through the [`ScanSource`] trait, with
//! points, the sensor origin, the scan → map transform and, where the data has
//! them, per-point class ids and other channels:
//!
//! - [`pcd`]: our own PCD reader and writer (ascii, binary, binary_compressed;
//!   tolerant of undeclared extra ASCII columns), and [`PcdSequence`] for the
//!   LA3DM-style folders `dir/prefix_<n>.pcd`;
//! - [`kitti`]: SemanticKITTI / KITTI odometry sequences ([`SemanticKitti`]),
//!   with input labels and ground truth from separate label folders;
//! - [`tartanair`]: TartanAir trajectory folders ([`TartanAir`]), as released (RGB, `.npy` depth,
//!   NED poses) or in the layout of the original `tartanair_node` (16-bit PNG depth, z-up world);
//! - [`rgbd`]: plain RGB-D folders ([`Rgbd`], `format: rgbd`), the layout `mlmap demo` writes;
//!   both are [`CameraSource`]s, so a front end can label their frames itself;
//! - [`rosbag`]: ROS 1 bags ([`rosbag::RosBagSource`], `format: rosbag`): PointCloud2 clouds with
//!   the origins from a PoseStamped topic, decoded by [`pointcloud2`] (offsets, padding, endianness);
//! - [`labels`]: label sets ([`LabelSet`]) read from `config/labels/*.yaml`;
//! - [`truth`]: dense ground truth ([`WorldTruth`]) for the voxel and reprojection protocols.
//!
//! Every failure is a [`DatasetError`] that names the file and what is wrong.
//!
//! ```
//! use mlmap_core::Scan;
//! use mlmap_datasets::{read_pcd, write_pcd, PcdEncoding};
//!
//! let mut scan = Scan::in_map_frame(vec![[1.0, 2.0, 0.5], [1.5, 2.0, 0.4]], [0.0, 0.0, 1.0]);
//! scan.labels = Some(vec![1, 3]);
//! let path = std::env::temp_dir().join("mlmap-datasets-doc-example.pcd");
//! write_pcd(&path, &scan, PcdEncoding::BinaryCompressed)?;
//! let back = read_pcd(&path)?;
//! assert_eq!(back.points, scan.points);
//! assert_eq!(back.labels, Some(vec![1, 3]));
//! # std::fs::remove_file(&path).ok();
//! # Ok::<(), mlmap_datasets::DatasetError>(())
//! ```
//!
//! Reading a SemanticKITTI sequence (predictions as the mapper's input):
//!
//! ```no_run
//! use mlmap_datasets::{ScanSource, SemanticKitti, SemanticKittiOptions};
//!
//! let sequence = SemanticKitti::open("../shared/data/semantickitti/sequences/08", SemanticKittiOptions::default())?;
//! for i in 0..sequence.len() {
//!     let scan = sequence.scan(i)?;
//!     let truth = sequence.ground_truth(i)?;
//!     println!("scan {i}: {} points, origin {:?}, {} ground-truth labels", scan.len(), scan.origin, truth.len());
//! }
//! # Ok::<(), mlmap_datasets::DatasetError>(())
//! ```

pub mod error;
pub mod frame;
pub mod kitti;
pub mod kitti_camera;
pub mod labels;
pub mod pcd;
pub mod pcd_sequence;
pub mod pointcloud2;
pub mod rgbd;
pub mod rosbag;
pub mod source;
pub mod tartanair;
pub mod truth;

#[cfg(test)]
mod test_data;

pub use error::DatasetError;
pub use frame::{RgbImage, RgbdFrame};
pub use kitti::{SemanticKitti, SemanticKittiOptions};
pub use labels::{LabelClass, LabelSet};
pub use pcd::{parse_pcd, read_pcd, read_pcd_header, write_pcd, PcdEncoding, PcdField, PcdHeader, ScalarKind};
pub use pcd_sequence::PcdSequence;
pub use rgbd::{Rgbd, RgbdOptions};
pub use source::{CameraSource, ScanSource};
pub use tartanair::{TartanAir, TartanAirLayout, TartanAirOptions};
pub use truth::{SurfaceSample, TruthFrame, WorldTruth};
