//! Step height: the largest height jump the robot would have to climb.
//!
//! 1. For each known cell, `h_step = max − min` of the known heights within
//!    `first_window_radius`.
//! 2. Over `second_window_radius`: `H = max h_step`, `N` = number of cells with
//!    `h_step > h_crit`, and `step = min(H, N / critical_cell_number · H)`.
//!    A jump seen by fewer than `critical_cell_number` cells (a single spike,
//!    a thin edge seen from afar) is thus scaled down; any step below `h_crit`
//!    counts no critical cell and gives `step = 0`.
//! 3. Score `st = 1 − step/h_crit` if `step < h_crit`, else 0.

use serde::Deserialize;

use crate::error::{require_positive, LabelingError, Result};
use crate::filters::{critical_score, per_cell};
use crate::grid::GridLayer;
use crate::neighborhood::CircleOffsets;

/// Parameters of the step filter (YAML section `step`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepParams {
    /// Window of the local max − min (m).
    pub first_window_radius: f64,
    /// Window over which critical cells are counted (m).
    pub second_window_radius: f64,
    /// h_crit: the highest step the robot can climb (m).
    pub critical_value: f64,
    /// Number of critical cells needed for the full step height to count.
    pub critical_cell_number: u32,
}

impl StepParams {
    pub fn validate(&self) -> Result<()> {
        require_positive("step.first_window_radius", self.first_window_radius)?;
        require_positive("step.second_window_radius", self.second_window_radius)?;
        require_positive("step.critical_value", self.critical_value)?;
        if self.critical_cell_number == 0 {
            return Err(LabelingError::InvalidParameter {
                name: "step.critical_cell_number",
                value: "0".into(),
                reason: "must be >= 1",
            });
        }
        Ok(())
    }
}

/// Both stages of the step filter.
#[derive(Clone, Debug, PartialEq)]
pub struct StepHeights {
    /// `max − min` within the first window (stage 1).
    pub local_height_difference: GridLayer,
    /// The step height after the critical-cell rule (stage 2).
    pub step_height: GridLayer,
}

/// Step heights of every known cell.
pub fn step_heights(elevation: &GridLayer, params: &StepParams) -> StepHeights {
    let geometry = *elevation.geometry();
    let res = geometry.resolution();
    let heights = elevation.values();

    let first = CircleOffsets::new(params.first_window_radius, res);
    let local = per_cell(&geometry, f32::NAN, |ix, iy| {
        if !heights[geometry.index(ix, iy)].is_finite() {
            return f32::NAN;
        }
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        first.for_each_in_grid(&geometry, ix, iy, |i, _, _| {
            let h = heights[i];
            if h.is_finite() {
                lo = lo.min(h);
                hi = hi.max(h);
            }
        });
        hi - lo
    });

    let second = CircleOffsets::new(params.second_window_radius, res);
    let h_crit = params.critical_value;
    let n_crit = params.critical_cell_number as f64;
    let step = per_cell(&geometry, f32::NAN, |ix, iy| {
        if !local[geometry.index(ix, iy)].is_finite() {
            return f32::NAN;
        }
        let mut max_step = 0.0f32;
        let mut critical_cells = 0usize;
        second.for_each_in_grid(&geometry, ix, iy, |i, _, _| {
            let h = local[i];
            if h.is_finite() {
                max_step = max_step.max(h);
                if h as f64 > h_crit {
                    critical_cells += 1;
                }
            }
        });
        let scaled = critical_cells as f64 / n_crit * max_step as f64;
        (max_step as f64).min(scaled) as f32
    });

    StepHeights {
        local_height_difference: GridLayer::from_sized(geometry, local),
        step_height: GridLayer::from_sized(geometry, step),
    }
}

/// Step score per cell from the step height.
pub fn step_score(step_height: &GridLayer, params: &StepParams) -> GridLayer {
    let values = step_height.values().iter().map(|&h| critical_score(h, params.critical_value)).collect();
    GridLayer::from_sized(*step_height.geometry(), values)
}
