//! OctoMap's sensor model (how much one hit or miss changes a voxel, and where its
//! log-odds are clamped) and its getters and setters on a tree.

use crate::error::Error;
use crate::ffi;
use crate::kind::TreeKind;
use crate::tree::Tree;

/// The five parameters of OctoMap's inverse sensor model, as probabilities.
///
/// liboctomap stores them as `f32` log-odds, so a value read back differs from the one
/// set in about the seventh digit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorModel {
    /// Probability assigned to the voxel a ray ends in.
    pub prob_hit: f64,
    /// Probability assigned to each voxel a ray passes through.
    pub prob_miss: f64,
    /// Lower bound of a voxel's occupancy probability.
    pub clamping_thres_min: f64,
    /// Upper bound of a voxel's occupancy probability.
    pub clamping_thres_max: f64,
    /// Voxels above this probability count as occupied.
    pub occupancy_thres: f64,
}

impl Default for SensorModel {
    /// liboctomap 1.9's defaults for a new tree.
    fn default() -> Self {
        SensorModel {
            prob_hit: 0.7,
            prob_miss: 0.4,
            clamping_thres_min: 0.1192,
            clamping_thres_max: 0.971,
            occupancy_thres: 0.5,
        }
    }
}

fn check_probability(name: &'static str, value: f64) -> Result<f64, Error> {
    if value > 0.0 && value < 1.0 {
        Ok(value)
    } else {
        Err(Error::InvalidProbability { name, value })
    }
}

impl<K: TreeKind> Tree<K> {
    /// All five sensor-model parameters.
    pub fn sensor_model(&self) -> SensorModel {
        let values = ffi::sensor_model(self.native());
        SensorModel {
            prob_hit: values.prob_hit,
            prob_miss: values.prob_miss,
            clamping_thres_min: values.clamping_thres_min,
            clamping_thres_max: values.clamping_thres_max,
            occupancy_thres: values.occupancy_thres,
        }
    }

    /// Sets all five parameters, or none if any is not a probability in (0, 1).
    pub fn set_sensor_model(&mut self, model: &SensorModel) -> Result<(), Error> {
        check_probability("prob_hit", model.prob_hit)?;
        check_probability("prob_miss", model.prob_miss)?;
        check_probability("clamping_thres_min", model.clamping_thres_min)?;
        check_probability("clamping_thres_max", model.clamping_thres_max)?;
        check_probability("occupancy_thres", model.occupancy_thres)?;
        self.set_prob_hit(model.prob_hit)?;
        self.set_prob_miss(model.prob_miss)?;
        self.set_clamping_thres_min(model.clamping_thres_min)?;
        self.set_clamping_thres_max(model.clamping_thres_max)?;
        self.set_occupancy_thres(model.occupancy_thres)
    }

    /// Probability assigned to the voxel a ray ends in.
    pub fn prob_hit(&self) -> f64 {
        self.sensor_model().prob_hit
    }

    /// Probability assigned to each voxel a ray passes through.
    pub fn prob_miss(&self) -> f64 {
        self.sensor_model().prob_miss
    }

    /// Lower clamping bound, as a probability.
    pub fn clamping_thres_min(&self) -> f64 {
        self.sensor_model().clamping_thres_min
    }

    /// Upper clamping bound, as a probability.
    pub fn clamping_thres_max(&self) -> f64 {
        self.sensor_model().clamping_thres_max
    }

    /// Probability above which a voxel counts as occupied.
    pub fn occupancy_thres(&self) -> f64 {
        self.sensor_model().occupancy_thres
    }

    /// See [`SensorModel::prob_hit`].
    pub fn set_prob_hit(&mut self, probability: f64) -> Result<(), Error> {
        let probability = check_probability("prob_hit", probability)?;
        ffi::set_prob_hit(self.native_mut(), probability);
        Ok(())
    }

    /// See [`SensorModel::prob_miss`].
    pub fn set_prob_miss(&mut self, probability: f64) -> Result<(), Error> {
        let probability = check_probability("prob_miss", probability)?;
        ffi::set_prob_miss(self.native_mut(), probability);
        Ok(())
    }

    /// See [`SensorModel::clamping_thres_min`].
    pub fn set_clamping_thres_min(&mut self, probability: f64) -> Result<(), Error> {
        let probability = check_probability("clamping_thres_min", probability)?;
        ffi::set_clamping_thres_min(self.native_mut(), probability);
        Ok(())
    }

    /// See [`SensorModel::clamping_thres_max`].
    pub fn set_clamping_thres_max(&mut self, probability: f64) -> Result<(), Error> {
        let probability = check_probability("clamping_thres_max", probability)?;
        ffi::set_clamping_thres_max(self.native_mut(), probability);
        Ok(())
    }

    /// See [`SensorModel::occupancy_thres`].
    pub fn set_occupancy_thres(&mut self, probability: f64) -> Result<(), Error> {
        let probability = check_probability("occupancy_thres", probability)?;
        ffi::set_occupancy_thres(self.native_mut(), probability);
        Ok(())
    }
}
