//! The synthetic world: a procedural, seeded outdoor scene with exact ground
//! truth, simulated sensors and a simulated segmentation network.
//!
//! A street with a road, curbs, sidewalks and stairs up to a porch, a row of
//! buildings, a garden wall, parked cars, lamp poles and trees; north of it a
//! park with grass, rolling bumps, a hill (gentle on one side, too steep on the
//! other), a gravel path and mud patches. The robot's trajectory drives along the
//! road, through a gap in the sidewalk and along the gravel path. Every frame
//! has a spinning LiDAR sweep and an RGB-D image, both ray cast against analytic
//! primitives and the terrain height field; the "network" turns ground truth into
//! predictions with class confusions, boundary errors, spatially correlated error
//! blobs and errors growing with range, at a chosen per-point accuracy, plus
//! noisy friction measurements. It feeds `mlmap demo`, evaluation, the
//! self-supervised labelling and network training.
//!
//! Optionally (`moving:` in the config, off by default) cars drive along the
//! street and pedestrians walk the sidewalks, some crossing the street, on
//! seeded paths: the sensors of frame `i` see them at their frame-`i` poses
//! ([`SyntheticWorld::moving_objects`]), their returns have the class `car`,
//! and the static truth (`truth_at`, `surface_samples`) leaves them out.
//!
//! Ground truth per surface point ([`SurfaceTruth`]) is a class from
//! `config/labels/synthetic.yaml` ([`CLASSES`]), an exact traversability (class
//! and geometry: slope against `robot.max_slope_rad`, step height against
//! `robot.max_step_m`) and a friction coefficient. The default robot limits are
//! 0.5 rad (29°) of slope and a 0.12 m step: the step is the labelling
//! pipeline's default robot `h_crit`; its `θ_crit` = 1.0 rad (57°) is where that
//! pipeline's slope *score* reaches zero, far steeper than a wheeled or small
//! legged robot climbs, so the hard limit here is lower. The world's 0.15 m curbs
//! are above the step limit, its 0.1 m stair risers below; its hill has a ~14°
//! side and a ~50° side.
//!
//! Frames are a pure function of the config (seed included): all randomness is
//! a counter-based hash of (seed, frame, ray or point index), so outputs are
//! bit-identical whatever the thread count.
//!
//! ```
//! use mlmap_sim::{class, SyntheticConfig, SyntheticWorld};
//!
//! let mut config = SyntheticConfig::default();
//! config.scans = 3;
//! config.lidar.azimuth_steps = 256;
//! let world = SyntheticWorld::generate(&config)?;
//! let frame = world.lidar(0);
//! assert_eq!(frame.scan.len(), frame.truth.len());
//! let labels = frame.scan.labels.as_ref().expect("predicted labels");
//! let correct = labels.iter().zip(&frame.truth).filter(|(l, t)| **l == t.class).count();
//! assert!(correct as f64 > 0.7 * frame.truth.len() as f64);
//!
//! // The road under the robot at the start is flat, traversable asphalt.
//! let start = world.pose(0).translation();
//! let ground = [start[0], start[1], world.ground_height(start[0], start[1])];
//! let truth = world.truth_at(ground, 0.01).expect("a surface");
//! assert_eq!((truth.class, truth.traversable), (class::ROAD, true));
//! # Ok::<(), mlmap_sim::SyntheticError>(())
//! ```

mod boundary;
mod camera;
mod classes;
mod config;
mod error;
mod grid;
mod ground;
mod hash;
mod layout;
mod lidar;
mod moving;
mod network;
mod primitives;
mod samples;
mod scene;
mod shading;
mod source;
mod terrain;
mod terrain_trace;
mod traffic;
mod trajectory;
mod truth;
mod world;

#[cfg(test)]
mod moving_tests;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod top_down;

pub use camera::{CameraFrame, NO_SURFACE};
pub use classes::{
    class, class_is_traversable, label_set, label_set_yaml, ClassInfo, SurfaceTruth, CLASSES, NUM_CLASSES,
};
pub use config::{
    CameraConfig, LidarConfig, MovingConfig, NetworkConfig, RobotConfig, SyntheticConfig, MAX_CARS, MAX_PEDESTRIANS,
    MAX_SENSOR_RANGE, MAX_SIZE, MIN_SIZE,
};
pub use error::SyntheticError;
pub use layout::Landmarks;
pub use lidar::LidarFrame;
pub use moving::{MovingKind, MovingObject, ON_SURFACE};
pub use source::SyntheticCamera;
pub use world::SyntheticWorld;
