//! Height variance of a single range measurement.
//!
//! The elevation map needs, for every point, the variance of its height. The
//! two models of the original configs are provided:
//!
//! * `perfect` (TartanAir): the sensor adds no noise. The original then gets
//!   its only variance from the pose covariance, which the dataset player
//!   publishes as zero, so every measurement ends up at the map's
//!   `min_variance` clamp. Here the model returns 0 and the map applies that
//!   clamp, giving the same constant small variance.
//! * `laser` (KITTI): anisotropic noise, standard deviation `min_radius` along
//!   the beam and `beam_constant + beam_angle · range` across it (Pomerleau et
//!   al., "Noise characterization of depth sensors for surface inspections").
//!   The height variance is that covariance projected onto the map's z axis:
//!   `σ_z² = σ_beam² · d_z² + σ_lateral² · (1 − d_z²)`, `d` the unit beam
//!   direction from the sensor origin. A downward beam is thus as precise as
//!   the range; a grazing beam has the (range-growing) footprint variance.
//!
//! The pose covariance term of the original is omitted: the labelling
//! pipeline feeds zero pose covariance.

use serde::Deserialize;

use crate::error::{require_non_negative, Result};

/// Noise model of the depth sensor (YAML key `sensor_processor`, field `type`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum SensorModel {
    /// No sensor noise; heights get the map's `min_variance`.
    #[default]
    Perfect,
    /// Anisotropic laser range noise.
    Laser {
        /// Standard deviation along the beam (m).
        min_radius: f64,
        /// Growth of the lateral standard deviation with range (rad, i.e. m per m).
        beam_angle: f64,
        /// Lateral standard deviation at zero range (m).
        beam_constant: f64,
    },
}

impl SensorModel {
    /// The laser parameters of the KITTI configs.
    pub const KITTI_LASER: SensorModel =
        SensorModel::Laser { min_radius: 0.018, beam_angle: 0.0006, beam_constant: 0.0015 };

    pub fn validate(&self) -> Result<()> {
        match *self {
            SensorModel::Perfect => Ok(()),
            SensorModel::Laser { min_radius, beam_angle, beam_constant } => {
                require_non_negative("sensor_processor.min_radius", min_radius)?;
                require_non_negative("sensor_processor.beam_angle", beam_angle)?;
                require_non_negative("sensor_processor.beam_constant", beam_constant)
            }
        }
    }

    /// Variance of the height of `point`, measured from `sensor_origin` (both map frame).
    ///
    /// The result is not clamped; the elevation map clamps it to its
    /// `[min_variance, max_variance]` range.
    pub fn height_variance(&self, point: [f64; 3], sensor_origin: [f64; 3]) -> f64 {
        match *self {
            SensorModel::Perfect => 0.0,
            SensorModel::Laser { min_radius, beam_angle, beam_constant } => {
                let d = [point[0] - sensor_origin[0], point[1] - sensor_origin[1], point[2] - sensor_origin[2]];
                let range = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                let beam_variance = min_radius * min_radius;
                let lateral_std = beam_constant + beam_angle * range;
                let lateral_variance = lateral_std * lateral_std;
                if range <= f64::EPSILON {
                    // No beam direction: take the larger of the two variances.
                    return beam_variance.max(lateral_variance);
                }
                let dz2 = (d[2] / range).powi(2);
                beam_variance * dz2 + lateral_variance * (1.0 - dz2)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perfect_model_adds_no_variance() {
        assert_eq!(SensorModel::Perfect.height_variance([1.0, 2.0, 3.0], [0.0; 3]), 0.0);
    }

    #[test]
    fn laser_vertical_beam_has_range_variance_and_horizontal_beam_lateral_variance() {
        let m = SensorModel::KITTI_LASER;
        let down = m.height_variance([0.0, 0.0, -10.0], [0.0; 3]);
        assert!((down - 0.018f64.powi(2)).abs() < 1e-15);
        let side = m.height_variance([10.0, 0.0, 0.0], [0.0; 3]);
        assert!((side - (0.0015 + 0.0006 * 10.0f64).powi(2)).abs() < 1e-15);
    }
}
