//! Parameters of the synthetic world: scene, sensors, simulated network, robot.
//!
//! The YAML form is the `synthetic:` section of `config/datasets/synthetic.yaml`;
//! every field has a default sized for `mlmap demo`, unknown fields are errors.

use serde::{Deserialize, Serialize};

use super::error::SyntheticError;

/// Everything that defines one synthetic world. The same config (seed included)
/// always gives bit-identical scans, images and ground truth.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SyntheticConfig {
    /// Seed of every random choice: layout jitter, sensor noise, network errors.
    pub seed: u64,
    /// Extent of the scene in metres along x (the road) and y, centred on the origin.
    pub size: [f64; 2],
    /// Number of sensor frames along the trajectory.
    pub scans: usize,
    pub lidar: LidarConfig,
    pub camera: CameraConfig,
    pub network: NetworkConfig,
    pub robot: RobotConfig,
    /// Cars and pedestrians moving during the run; none by default. Left out
    /// of the serialised form while it is the default, so configs without it
    /// read and write as before.
    #[serde(skip_serializing_if = "MovingConfig::is_default")]
    pub moving: MovingConfig,
}

/// A spinning multi-beam LiDAR (Velodyne-like): beams evenly spread between
/// `fov_down_deg` and `fov_up_deg`, `azimuth_steps` firings per revolution.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LidarConfig {
    pub beams: usize,
    pub azimuth_steps: usize,
    pub fov_up_deg: f64,
    pub fov_down_deg: f64,
    /// Returns farther than this are dropped (m).
    pub max_range: f64,
    /// Standard deviation of the Gaussian range noise along each beam (m).
    pub range_noise_std: f64,
    /// Height of the sensor above the ground under the robot (m).
    pub mount_height: f64,
}

/// A pinhole RGB-D camera looking forward, rigidly mounted on the LiDAR.
///
/// Pixel `(u, v)` (0-based column, row) looks along `((u - cx)/fx, (v - cy)/fy, 1)`
/// in the optical frame (x right, y down, z forward).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraConfig {
    pub width: usize,
    pub height: usize,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    /// Depth noise standard deviation at 1 m; it grows linearly with depth,
    /// as stereo and time-of-flight errors do (m per m).
    pub depth_noise_std: f64,
    /// Surfaces farther than this have no depth and no label (m).
    pub max_depth: f64,
    /// Downward tilt of the optical axis, so the image shows the ground ahead (degrees).
    pub pitch_down_deg: f64,
    /// Camera centre in the LiDAR frame (x forward, y left, z up; m).
    pub offset: [f64; 3],
}

/// The simulated segmentation network that turns ground truth into predictions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetworkConfig {
    /// Fraction of points (and of labelled pixels) whose predicted class is right,
    /// realised exactly per frame.
    pub semantic_accuracy: f64,
    /// Fraction of points (and pixels) whose predicted traversability is right.
    pub traversability_accuracy: f64,
    /// Size of the spatially correlated error blobs (m).
    pub blob_scale_m: f64,
    /// How fast errors become more likely with range: the error score rises by
    /// this much per metre, in units of the blob field's standard deviation.
    pub range_error_growth: f64,
    /// Points this close to a surface of another class may take that class (m).
    pub boundary_width_m: f64,
    /// Standard deviation of the Gaussian friction-measurement noise.
    pub friction_noise_std: f64,
    /// Share of the blob field that is the same in every frame (systematic errors
    /// that fusion cannot remove); the rest is new each frame.
    pub persistent_error_share: f64,
}

/// What the robot can drive over; these limits decide the exact traversability
/// ground truth together with the class (see `SurfaceTruth`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotConfig {
    /// Steepest terrain slope the robot can climb (rad).
    pub max_slope_rad: f64,
    /// Highest step (curb, stair riser, ledge) the robot can climb (m).
    pub max_step_m: f64,
    /// Ground within this horizontal distance of a higher step is untraversable:
    /// the robot's footprint would straddle it (m).
    pub step_window_m: f64,
}

/// Objects that move along seeded paths during the run (see `moving.rs`): cars
/// on the street's one-way lane and pedestrians on the sidewalks, some crossing
/// the street. Their returns have the class `car`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MovingConfig {
    /// Cars driving along the street against the robot's direction of travel.
    #[serde(deserialize_with = "car_count")]
    pub cars: usize,
    /// Pedestrians walking along the sidewalks; every third one, from the first, crosses the street.
    #[serde(deserialize_with = "pedestrian_count")]
    pub pedestrians: usize,
    /// Mean car speed (m/s); each car keeps its own speed within ±10 % of it.
    pub car_speed: f64,
    /// Mean walking speed (m/s); each pedestrian within ±20 % of it.
    pub pedestrian_speed: f64,
    /// Time from one frame to the next (s): how far the objects move between frames.
    pub frame_interval_s: f64,
    /// Added to the world seed for the objects' draws only: other traffic in the same world.
    pub seed_offset: u64,
}

impl MovingConfig {
    /// Whether the config moves nothing.
    pub fn is_empty(&self) -> bool {
        self.cars == 0 && self.pedestrians == 0
    }

    fn is_default(&self) -> bool {
        *self == MovingConfig::default()
    }
}

impl Default for SyntheticConfig {
    fn default() -> Self {
        SyntheticConfig {
            seed: 7,
            size: [56.0, 48.0],
            scans: 20,
            lidar: LidarConfig::default(),
            camera: CameraConfig::default(),
            network: NetworkConfig::default(),
            robot: RobotConfig::default(),
            moving: MovingConfig::default(),
        }
    }
}

impl Default for MovingConfig {
    fn default() -> Self {
        MovingConfig {
            cars: 0,
            pedestrians: 0,
            car_speed: 6.0,
            pedestrian_speed: 1.4,
            frame_interval_s: 1.0,
            seed_offset: 0,
        }
    }
}

impl Default for LidarConfig {
    fn default() -> Self {
        LidarConfig {
            beams: 32,
            azimuth_steps: 1024,
            fov_up_deg: 15.0,
            fov_down_deg: -25.0,
            max_range: 35.0,
            range_noise_std: 0.02,
            mount_height: 1.0,
        }
    }
}

impl Default for CameraConfig {
    fn default() -> Self {
        CameraConfig {
            width: 256,
            height: 192,
            fx: 160.0,
            fy: 160.0,
            cx: 127.5,
            cy: 95.5,
            depth_noise_std: 0.01,
            max_depth: 40.0,
            pitch_down_deg: 8.0,
            offset: [0.05, 0.0, -0.15],
        }
    }
}

impl Default for NetworkConfig {
    fn default() -> Self {
        NetworkConfig {
            semantic_accuracy: 0.8,
            traversability_accuracy: 0.85,
            blob_scale_m: 2.0,
            range_error_growth: 0.04,
            boundary_width_m: 0.3,
            friction_noise_std: 0.05,
            persistent_error_share: 0.3,
        }
    }
}

impl Default for RobotConfig {
    /// About 29° of slope and the 0.12 m step of the labelling pipeline's default
    /// robot (`h_crit`); see the module documentation for the reasoning.
    fn default() -> Self {
        RobotConfig { max_slope_rad: 0.5, max_step_m: 0.12, step_window_m: 0.15 }
    }
}

/// The smallest scene the fixed parts of the layout (road, sidewalks, building
/// row, park with its hill) fit into.
pub const MIN_SIZE: [f64; 2] = [40.0, 36.0];
/// Largest scene extent accepted (m): a drive along the road of up to 10 km
/// (the layout repeats its street furniture along x), 1 km across.
pub const MAX_SIZE: [f64; 2] = [10_000.0, 1000.0];
/// Largest LiDAR range and camera depth accepted (m).
pub const MAX_SENSOR_RANGE: f64 = 200.0;

impl SyntheticConfig {
    /// Checks every value; the error names the first bad field and why.
    pub fn validate(&self) -> Result<(), SyntheticError> {
        for (axis, ((&value, &min), &max)) in self.size.iter().zip(&MIN_SIZE).zip(&MAX_SIZE).enumerate() {
            let field = if axis == 0 { "synthetic.size[0]" } else { "synthetic.size[1]" };
            if !value.is_finite() || value < min || value > max {
                return Err(SyntheticError::invalid(field, format!("must be between {min} and {max} m (got {value})")));
            }
        }
        at_least("synthetic.scans", self.scans, 1)?;
        self.lidar.validate()?;
        self.camera.validate()?;
        self.network.validate()?;
        self.robot.validate()?;
        self.moving.validate()
    }
}

impl LidarConfig {
    fn validate(&self) -> Result<(), SyntheticError> {
        at_least("synthetic.lidar.beams", self.beams, 1)?;
        at_most("synthetic.lidar.beams", self.beams, 4096)?;
        at_least("synthetic.lidar.azimuth_steps", self.azimuth_steps, 1)?;
        at_most("synthetic.lidar.azimuth_steps", self.azimuth_steps, 65_536)?;
        within("synthetic.lidar.fov_up_deg", self.fov_up_deg, -90.0, 90.0)?;
        within("synthetic.lidar.fov_down_deg", self.fov_down_deg, -90.0, 90.0)?;
        if self.fov_down_deg > self.fov_up_deg || (self.beams > 1 && self.fov_down_deg == self.fov_up_deg) {
            return Err(SyntheticError::invalid(
                "synthetic.lidar.fov_down_deg",
                format!("must be below fov_up_deg (got {} and {})", self.fov_down_deg, self.fov_up_deg),
            ));
        }
        positive_up_to("synthetic.lidar.max_range", self.max_range, MAX_SENSOR_RANGE)?;
        within("synthetic.lidar.range_noise_std", self.range_noise_std, 0.0, 1.0)?;
        positive_up_to("synthetic.lidar.mount_height", self.mount_height, 10.0)
    }
}

impl CameraConfig {
    fn validate(&self) -> Result<(), SyntheticError> {
        at_least("synthetic.camera.width", self.width, 1)?;
        at_most("synthetic.camera.width", self.width, 8192)?;
        at_least("synthetic.camera.height", self.height, 1)?;
        at_most("synthetic.camera.height", self.height, 8192)?;
        positive_up_to("synthetic.camera.fx", self.fx, 1e6)?;
        positive_up_to("synthetic.camera.fy", self.fy, 1e6)?;
        within("synthetic.camera.cx", self.cx, -1e6, 1e6)?;
        within("synthetic.camera.cy", self.cy, -1e6, 1e6)?;
        within("synthetic.camera.depth_noise_std", self.depth_noise_std, 0.0, 1.0)?;
        positive_up_to("synthetic.camera.max_depth", self.max_depth, MAX_SENSOR_RANGE)?;
        within("synthetic.camera.pitch_down_deg", self.pitch_down_deg, -90.0, 90.0)?;
        for value in self.offset {
            within("synthetic.camera.offset", value, -5.0, 5.0)?;
        }
        Ok(())
    }
}

impl NetworkConfig {
    fn validate(&self) -> Result<(), SyntheticError> {
        within("synthetic.network.semantic_accuracy", self.semantic_accuracy, 0.0, 1.0)?;
        within("synthetic.network.traversability_accuracy", self.traversability_accuracy, 0.0, 1.0)?;
        positive_up_to("synthetic.network.blob_scale_m", self.blob_scale_m, 1000.0)?;
        within("synthetic.network.range_error_growth", self.range_error_growth, 0.0, 100.0)?;
        within("synthetic.network.boundary_width_m", self.boundary_width_m, 0.0, 10.0)?;
        within("synthetic.network.friction_noise_std", self.friction_noise_std, 0.0, 10.0)?;
        within("synthetic.network.persistent_error_share", self.persistent_error_share, 0.0, 1.0)
    }
}

impl RobotConfig {
    fn validate(&self) -> Result<(), SyntheticError> {
        let field = "synthetic.robot.max_slope_rad";
        if !(self.max_slope_rad > 0.0 && self.max_slope_rad < std::f64::consts::FRAC_PI_2) {
            return Err(SyntheticError::invalid(
                field,
                format!("must be between 0 and pi/2 rad (got {})", self.max_slope_rad),
            ));
        }
        positive_up_to("synthetic.robot.max_step_m", self.max_step_m, 10.0)?;
        within("synthetic.robot.step_window_m", self.step_window_m, 0.0, 2.0)
    }
}

impl MovingConfig {
    fn validate(&self) -> Result<(), SyntheticError> {
        at_most("synthetic.moving.cars", self.cars, MAX_CARS)?;
        at_most("synthetic.moving.pedestrians", self.pedestrians, MAX_PEDESTRIANS)?;
        positive_up_to("synthetic.moving.car_speed", self.car_speed, 40.0)?;
        positive_up_to("synthetic.moving.pedestrian_speed", self.pedestrian_speed, 5.0)?;
        positive_up_to("synthetic.moving.frame_interval_s", self.frame_interval_s, 10.0)
    }
}

/// A count, read so that a negative or fractional one is an error naming its
/// key (the serde path is lost when the section comes as a YAML value).
fn count<'de, D: serde::Deserializer<'de>>(deserializer: D, field: &str) -> Result<usize, D::Error> {
    let value = f64::deserialize(deserializer)?;
    if !(value >= 0.0 && value.fract() == 0.0 && value <= u32::MAX as f64) {
        return Err(serde::de::Error::custom(format!("{field}: must be a whole number, 0 or more (got {value})")));
    }
    Ok(value as usize)
}

fn car_count<'de, D: serde::Deserializer<'de>>(deserializer: D) -> Result<usize, D::Error> {
    count(deserializer, "synthetic.moving.cars")
}

fn pedestrian_count<'de, D: serde::Deserializer<'de>>(deserializer: D) -> Result<usize, D::Error> {
    count(deserializer, "synthetic.moving.pedestrians")
}

/// Most cars and pedestrians accepted; whether they fit is decided when the
/// world is generated (a small street holds fewer).
pub const MAX_CARS: usize = 100;
pub const MAX_PEDESTRIANS: usize = 500;

fn at_least(field: &'static str, value: usize, min: usize) -> Result<(), SyntheticError> {
    if value < min {
        return Err(SyntheticError::invalid(field, format!("must be at least {min} (got {value})")));
    }
    Ok(())
}

fn at_most(field: &'static str, value: usize, max: usize) -> Result<(), SyntheticError> {
    if value > max {
        return Err(SyntheticError::invalid(field, format!("must be at most {max} (got {value})")));
    }
    Ok(())
}

/// A finite value in `[lo, hi]` (NaN fails).
fn within(field: &'static str, value: f64, lo: f64, hi: f64) -> Result<(), SyntheticError> {
    if !(value >= lo && value <= hi) {
        return Err(SyntheticError::invalid(field, format!("must be between {lo} and {hi} (got {value})")));
    }
    Ok(())
}

/// A finite value in `(0, hi]`.
fn positive_up_to(field: &'static str, value: f64, hi: f64) -> Result<(), SyntheticError> {
    if !(value > 0.0 && value <= hi) {
        return Err(SyntheticError::invalid(field, format!("must be positive and at most {hi} (got {value})")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error_of(change: impl FnOnce(&mut SyntheticConfig)) -> String {
        let mut config = SyntheticConfig::default();
        change(&mut config);
        config.validate().expect_err("the change must be rejected").to_string()
    }

    #[test]
    fn defaults_are_valid() {
        SyntheticConfig::default().validate().expect("defaults validate");
    }

    #[test]
    fn nonsense_values_are_rejected_with_the_field_named() {
        assert_eq!(error_of(|c| c.lidar.beams = 0), "synthetic.lidar.beams: must be at least 1 (got 0)");
        assert!(error_of(|c| c.size = [-5.0, 48.0]).starts_with("synthetic.size[0]: must be between 40"));
        assert!(error_of(|c| c.size[1] = f64::NAN).starts_with("synthetic.size[1]:"));
        assert!(error_of(|c| c.size[0] = 20_000.0).contains("between 40 and 10000 m"));
        assert!(error_of(|c| c.size[1] = 5000.0).contains("between 36 and 1000 m"));
        assert!(error_of(|c| c.network.semantic_accuracy = 1.2)
            .starts_with("synthetic.network.semantic_accuracy: must be between 0 and 1 (got 1.2)"));
        assert!(error_of(|c| c.network.traversability_accuracy = -0.1)
            .starts_with("synthetic.network.traversability_accuracy:"));
        assert!(error_of(|c| c.scans = 0).starts_with("synthetic.scans:"));
        assert!(error_of(|c| c.lidar.fov_down_deg = 20.0).starts_with("synthetic.lidar.fov_down_deg: must be below"));
        assert!(error_of(|c| c.lidar.max_range = 0.0).starts_with("synthetic.lidar.max_range:"));
        assert!(error_of(|c| c.camera.fx = f64::INFINITY).starts_with("synthetic.camera.fx:"));
        assert!(error_of(|c| c.camera.width = 0).starts_with("synthetic.camera.width:"));
        assert!(error_of(|c| c.network.blob_scale_m = 0.0).starts_with("synthetic.network.blob_scale_m:"));
        assert!(error_of(|c| c.robot.max_slope_rad = 2.0).starts_with("synthetic.robot.max_slope_rad:"));
        assert!(error_of(|c| c.robot.max_step_m = -1.0).starts_with("synthetic.robot.max_step_m:"));
        assert!(error_of(|c| c.moving.cars = 1000).starts_with("synthetic.moving.cars: must be at most 100"));
        assert!(error_of(|c| c.moving.pedestrians = 10_000).starts_with("synthetic.moving.pedestrians:"));
        assert!(error_of(|c| c.moving.car_speed = f64::NAN).starts_with("synthetic.moving.car_speed:"));
        assert!(error_of(|c| c.moving.pedestrian_speed = -1.0).starts_with("synthetic.moving.pedestrian_speed:"));
        assert!(error_of(|c| c.moving.frame_interval_s = 0.0).starts_with("synthetic.moving.frame_interval_s:"));
    }

    #[test]
    fn yaml_sections_fill_in_defaults_and_reject_unknown_fields() {
        let config: SyntheticConfig =
            serde_yaml_ng::from_str("seed: 3\nlidar: {beams: 16}\nnetwork: {semantic_accuracy: 0.7}\n")
                .expect("parses");
        assert_eq!(config.seed, 3);
        assert_eq!(config.lidar.beams, 16);
        assert_eq!(config.lidar.azimuth_steps, LidarConfig::default().azimuth_steps);
        assert_eq!(config.network.semantic_accuracy, 0.7);
        assert_eq!(config.camera, CameraConfig::default());
        let err = serde_yaml_ng::from_str::<SyntheticConfig>("lidar: {beam: 16}\n").expect_err("typo is rejected");
        assert!(err.to_string().contains("unknown field `beam`"), "{err}");
    }

    #[test]
    fn moving_objects_are_off_by_default_and_left_out_of_the_written_config() {
        let config = SyntheticConfig::default();
        assert!(config.moving.is_empty());
        let written = serde_yaml_ng::to_string(&config).expect("serialises");
        assert!(!written.contains("moving"), "{written}");
        let moving: SyntheticConfig = serde_yaml_ng::from_str("moving: {cars: 2, pedestrians: 3}\n").expect("parses");
        assert_eq!((moving.moving.cars, moving.moving.pedestrians), (2, 3));
        assert!(serde_yaml_ng::to_string(&moving).expect("serialises").contains("moving"));
        let value: serde_yaml_ng::Value = serde_yaml_ng::from_str("moving: {cars: -1}\n").expect("YAML");
        let negative = serde_yaml_ng::from_value::<SyntheticConfig>(value).expect_err("negative count");
        assert!(negative.to_string().starts_with("synthetic.moving.cars: must be a whole number"), "{negative}");
        let half =
            serde_yaml_ng::from_str::<SyntheticConfig>("moving: {pedestrians: 2.5}\n").expect_err("half a person");
        assert!(half.to_string().contains("synthetic.moving.pedestrians: must be a whole number"), "{half}");
    }
}
