//! The traversability score: weighted sum of the slope, step and roughness scores.
//!
//! `t = w_slope · s + w_step · st + w_roughness · r` with each score already
//! 0 at or above its critical value (the original filter chain). With weights
//! summing to 1 this equals the paper's
//! `t = 1 − w₁ s/s_crit − w₂ r/r_crit − w₃ h/h_crit` wherever no characteristic
//! is critical. The paper additionally sets `t = 0` as soon as one
//! characteristic is critical; that rule is available as
//! `zero_if_any_critical` (off by default, like the original code).
//! A cell is traversable when `t > threshold`.

use serde::Deserialize;

use crate::error::{require_non_negative, LabelingError, Result};
use crate::filters::normals::{surface_normals, NormalField, SurfaceNormalParams};
use crate::filters::roughness::{roughness, roughness_score, RoughnessParams};
use crate::filters::slope::{slope_angle, slope_score, SlopeParams};
use crate::filters::step::{step_heights, step_score, StepParams};
use crate::grid::{GridGeometry, GridLayer};

/// Weights of the three scores (YAML section `weights`); they must sum to 1.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TraversabilityWeights {
    pub slope: f64,
    pub step: f64,
    pub roughness: f64,
}

impl Default for TraversabilityWeights {
    fn default() -> Self {
        let third = 1.0 / 3.0;
        TraversabilityWeights { slope: third, step: third, roughness: third }
    }
}

/// All parameters of the filter chain, named as in the original filter configs.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TraversabilityParams {
    pub surface_normals: SurfaceNormalParams,
    pub slope: SlopeParams,
    pub step: StepParams,
    pub roughness: RoughnessParams,
    #[serde(default)]
    pub weights: TraversabilityWeights,
    /// A cell is traversable when its score is strictly above this.
    #[serde(default = "default_threshold")]
    pub threshold: f64,
    /// The paper's rule: score 0 as soon as one characteristic is critical.
    #[serde(default)]
    pub zero_if_any_critical: bool,
}

fn default_threshold() -> f64 {
    0.5
}

impl Default for TraversabilityParams {
    /// The TartanAir filter config, which is also the paper's setting
    /// (θ_crit 1.0 rad, h_crit 0.12 m, ρ_crit 0.05 m, weights 1/3, threshold 0.5).
    fn default() -> Self {
        Self::tartan_air()
    }
}

impl TraversabilityParams {
    /// `tartan_air_filter_parameter.yaml`.
    pub fn tartan_air() -> Self {
        TraversabilityParams {
            surface_normals: SurfaceNormalParams { radius: 0.12 },
            slope: SlopeParams { critical_value: 1.0 },
            step: StepParams {
                first_window_radius: 0.11,
                second_window_radius: 0.11,
                critical_value: 0.12,
                critical_cell_number: 4,
            },
            roughness: RoughnessParams { estimation_radius: 0.15, critical_value: 0.05 },
            weights: TraversabilityWeights::default(),
            threshold: default_threshold(),
            zero_if_any_critical: false,
        }
    }

    /// `kitti_filter_parameter.yaml` (used for KITTI sequence 10).
    pub fn kitti() -> Self {
        TraversabilityParams {
            surface_normals: SurfaceNormalParams { radius: 0.3 },
            slope: SlopeParams { critical_value: 1.2 },
            step: StepParams {
                first_window_radius: 0.3,
                second_window_radius: 0.3,
                critical_value: 0.4,
                critical_cell_number: 4,
            },
            roughness: RoughnessParams { estimation_radius: 0.5, critical_value: 0.6 },
            ..Self::tartan_air()
        }
    }

    pub fn validate(&self) -> Result<()> {
        self.surface_normals.validate()?;
        self.slope.validate()?;
        self.step.validate()?;
        self.roughness.validate()?;
        let w = &self.weights;
        require_non_negative("weights.slope", w.slope)?;
        require_non_negative("weights.step", w.step)?;
        require_non_negative("weights.roughness", w.roughness)?;
        let sum = w.slope + w.step + w.roughness;
        if (sum - 1.0).abs() > 1e-6 {
            return Err(LabelingError::InvalidParameter {
                name: "weights",
                value: sum.to_string(),
                reason: "the three weights must sum to 1",
            });
        }
        if !self.threshold.is_finite() {
            return Err(LabelingError::InvalidParameter {
                name: "threshold",
                value: self.threshold.to_string(),
                reason: "must be finite",
            });
        }
        Ok(())
    }
}

/// Every layer the filter chain produces, on the elevation map's grid.
#[derive(Clone, Debug, PartialEq)]
pub struct TraversabilityMap {
    pub elevation: GridLayer,
    pub normals: NormalField,
    /// θ (rad).
    pub slope: GridLayer,
    pub slope_score: GridLayer,
    /// Step height after the critical-cell rule (m).
    pub step_height: GridLayer,
    pub step_score: GridLayer,
    /// ρ (m).
    pub roughness: GridLayer,
    pub roughness_score: GridLayer,
    /// The combined score in [0, 1]; `NaN` where the elevation is unknown.
    pub traversability: GridLayer,
    /// The threshold used by [`TraversabilityMap::is_traversable_at`].
    pub threshold: f64,
}

impl TraversabilityMap {
    pub fn geometry(&self) -> &GridGeometry {
        self.elevation.geometry()
    }

    /// `Some(score > threshold)` at a map position; `None` outside or unknown.
    pub fn is_traversable_at(&self, x: f64, y: f64) -> Option<bool> {
        let t = self.traversability.at_position(x, y)?;
        t.is_finite().then_some(t as f64 > self.threshold)
    }
}

/// Runs the filter chain on an elevation layer (`NaN` = unknown).
pub fn compute_traversability(elevation: &GridLayer, params: &TraversabilityParams) -> Result<TraversabilityMap> {
    params.validate()?;
    let normals = surface_normals(elevation, params.surface_normals.radius);
    let slope = slope_angle(&normals);
    let slope_score = slope_score(&slope, &params.slope);
    let step_height = step_heights(elevation, &params.step).step_height;
    let step_score = step_score(&step_height, &params.step);
    let roughness = roughness(elevation, &normals, params.roughness.estimation_radius);
    let roughness_score = roughness_score(&roughness, &params.roughness);

    let w = &params.weights;
    let values = slope_score
        .values()
        .iter()
        .zip(step_score.values())
        .zip(roughness_score.values())
        .map(|((&s, &st), &r)| {
            if params.zero_if_any_critical && (s == 0.0 || st == 0.0 || r == 0.0) {
                return 0.0;
            }
            (w.slope * s as f64 + w.step * st as f64 + w.roughness * r as f64) as f32
        })
        .collect();
    let traversability = GridLayer::from_sized(*elevation.geometry(), values);

    Ok(TraversabilityMap {
        elevation: elevation.clone(),
        normals,
        slope,
        slope_score,
        step_height,
        step_score,
        roughness,
        roughness_score,
        traversability,
        threshold: params.threshold,
    })
}
