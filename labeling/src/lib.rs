//! Self-supervised traversability labels from point clouds, poses and depth images.
//!
//! This crate reproduces the labelling pipeline of "Multitask Learning for
//! Scalable and Dense Multilayer Bayesian Map Inference" (Section
//! "Self-Supervised Traversability Labeling"): point clouds and sensor poses
//! are fused into a 2.5-D [`ElevationMap`] (per-cell height and variance,
//! 1-D Kalman update behind a Mahalanobis gate); slope, step and roughness
//! filters turn the heights into scores, combined into a traversability
//! score per cell ([`compute_traversability`]); the grid is then projected
//! into camera images through their depth ([`project_traversability`]), giving
//! label images with 1 = traversable, 0 = untraversable, 255 = unknown, which
//! can be ANDed with a semantic traversability image
//! ([`and_with_semantic_traversability`]) and scored with
//! [`TraversabilityIou`]. The parameter sets of the original configs are YAML
//! files under `config/labeling/` ([`LabelingConfig`]).
//!
//! Choices where the original (ANYbotics elevation mapping and
//! traversability estimation, ganlumomo/traversability_labeling_ws) was
//! followed in spirit rather than to the letter, each documented in its module:
//!
//! * multiple returns per cell within one scan keep the highest surface;
//!   outliers against earlier scans widen the variance by
//!   `multi_height_noise` ([`elevation_map`]); no second "fused" map;
//! * the laser model projects its beam-aligned covariance onto z and ignores
//!   the (zero) pose covariance ([`sensor_model`]);
//! * a lone cell has roughness 0, not `NaN` ([`filters::roughness`]);
//! * projected pixels without information are 255, not 0, and an optional
//!   height check is available ([`projection`]);
//! * the paper's "score 0 if any characteristic is critical" is an option,
//!   off by default like the original code ([`traversability`]).
//!
//! ```
//! use mlmap_core::{Scan, Transform};
//! use mlmap_labeling::{
//!     compute_traversability, project_traversability, CameraIntrinsics, DepthImage,
//!     ElevationMap, ElevationMapParams, LabelingConfig,
//! };
//!
//! let config = LabelingConfig::builtin("tartan_air")?;
//! let params =
//!     ElevationMapParams { length_in_x: 10.0, length_in_y: 10.0, ..config.elevation_map.clone() };
//! let mut map = ElevationMap::new(params, [0.0, 0.0])?;
//!
//! // Flat ground seen from 2 m above: one point every 5 cm over 4 m × 4 m.
//! let points: Vec<[f32; 3]> = (0..80)
//!     .flat_map(|i| (0..80).map(move |j| [-2.0 + i as f32 * 0.05, -2.0 + j as f32 * 0.05, 0.0]))
//!     .collect();
//! map.integrate_scan(&Scan::in_map_frame(points, [0.0, 0.0, 2.0]));
//!
//! let traversability = compute_traversability(&map.elevation_layer(), &config.traversability)?;
//! assert_eq!(traversability.is_traversable_at(0.0, 0.0), Some(true));
//!
//! // A camera 2 m up looking straight down (optical x → map x, y → −y, z → −z).
//! let camera_to_map = Transform::from_row_major(&[
//!     1.0, 0.0, 0.0, 0.0, //
//!     0.0, -1.0, 0.0, 0.0, //
//!     0.0, 0.0, -1.0, 2.0,
//! ]);
//! let depth = vec![2.0f32; 64 * 48];
//! let labels = project_traversability(
//!     &traversability,
//!     &DepthImage::new(64, 48, &depth)?,
//!     &CameraIntrinsics { fx: 50.0, fy: 50.0, cx: 32.0, cy: 24.0 },
//!     &camera_to_map,
//!     &config.projection,
//! )?;
//! assert!(labels.iter().all(|&label| label == 1));
//! # Ok::<(), mlmap_labeling::LabelingError>(())
//! ```

pub mod config;
pub mod elevation_map;
pub mod error;
pub mod filters;
pub mod grid;
pub mod image_out;
pub mod iou;
pub mod neighborhood;
pub mod projection;
pub mod semantic_filter;
pub mod sensor_model;
pub mod traversability;

pub use config::{LabelingConfig, BUILTIN_CONFIG_NAMES};
pub use elevation_map::{CellUpdate, ElevationMap, ElevationMapParams, IntegrationStats};
pub use error::{LabelingError, Result};
pub use filters::normals::{plane_normal, surface_normals, NormalField, SurfaceNormalParams};
pub use filters::roughness::{plane_residual_std, roughness, roughness_score, RoughnessParams};
pub use filters::slope::{slope_angle, slope_score, SlopeParams};
pub use filters::step::{step_heights, step_score, StepHeights, StepParams};
pub use grid::{GridGeometry, GridLayer};
pub use iou::TraversabilityIou;
pub use projection::{
    depth_from_u16, project_scores, project_traversability, CameraIntrinsics, DepthImage, ProjectionOptions,
    TRAVERSABLE, UNKNOWN, UNTRAVERSABLE,
};
pub use semantic_filter::{and_with_semantic_traversability, semantic_traversability};
pub use sensor_model::SensorModel;
pub use traversability::{compute_traversability, TraversabilityMap, TraversabilityParams, TraversabilityWeights};
