//! 2.5-D elevation map: one height and one height variance per cell.
//!
//! Each measurement is fused into its cell with a 1-D Kalman update,
//! `h ← (σ_m² h + σ² z) / (σ² + σ_m²)`, `σ² ← σ² σ_m² / (σ² + σ_m²)`, after a
//! Mahalanobis gate `|z − h| / σ ≤ mahalanobis_distance_threshold`.
//!
//! A measurement that fails the gate is handled as the original
//! (ANYbotics elevation mapping) does, with "the same scan" standing in for its
//! scan-duration time test:
//!
//! * the cell was last updated by **this** scan and the point is higher: the
//!   point replaces the estimate. Several returns in one cell and one sweep
//!   (a wall face, an overhang, vegetation) thus leave the highest surface,
//!   which is what a ground robot has to climb over;
//! * the cell was last updated by this scan and the point is lower: ignored;
//! * the cell was last updated by an **earlier** scan: the point is rejected
//!   as an outlier and the cell's variance grows by `multi_height_noise`, so a
//!   terrain change is accepted once enough disagreeing scans have widened the
//!   gate.
//!
//! Variances are clamped: below `min_variance` they are raised to it (this
//! also turns the `perfect` sensor model into a constant small variance);
//! above `max_variance` the variance becomes infinite, the estimate keeps its
//! height but the next measurement replaces it (the original's clamp rule).
//! The original's second, "fused" map (horizontal-uncertainty smoothing) is
//! not reproduced; the filters here read the raw map.

use mlmap_core::Scan;
use serde::Deserialize;

use crate::error::{require_non_negative, require_positive, LabelingError, Result};
use crate::grid::{GridGeometry, GridLayer};
use crate::sensor_model::SensorModel;

/// Parameters of the elevation map, named as in the original configs.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ElevationMapParams {
    /// Cell size (m).
    pub resolution: f64,
    /// Map extent along x (m).
    pub length_in_x: f64,
    /// Map extent along y (m).
    pub length_in_y: f64,
    /// Re-centre the map on each scan's sensor origin (robot-centric map);
    /// `false` keeps a fixed global map.
    pub robot_centric: bool,
    /// Lower clamp of every variance (m²).
    pub min_variance: f64,
    /// Variances above this (m²) become infinite: the cell's height is no longer trusted.
    pub max_variance: f64,
    /// Gate of the Kalman update, in standard deviations.
    pub mahalanobis_distance_threshold: f64,
    /// Variance (m²) added to a cell for every outlier from a later scan.
    pub multi_height_noise: f64,
    /// Sensor noise model.
    pub sensor_processor: SensorModel,
}

impl Default for ElevationMapParams {
    /// The TartanAir configuration (0.1 m cells, perfect sensor).
    fn default() -> Self {
        Self::tartan_air()
    }
}

impl ElevationMapParams {
    /// TartanAir: 80 m × 80 m, 0.1 m cells, perfect sensor model.
    pub fn tartan_air() -> Self {
        ElevationMapParams {
            resolution: 0.1,
            length_in_x: 80.0,
            length_in_y: 80.0,
            robot_centric: true,
            min_variance: 1e-4,
            max_variance: 1e4,
            mahalanobis_distance_threshold: 2.5,
            multi_height_noise: 2e-5,
            sensor_processor: SensorModel::Perfect,
        }
    }

    /// KITTI: 80 m × 80 m, 0.2 m cells, laser sensor model.
    pub fn kitti() -> Self {
        ElevationMapParams { resolution: 0.2, sensor_processor: SensorModel::KITTI_LASER, ..Self::tartan_air() }
    }

    pub fn validate(&self) -> Result<()> {
        require_positive("elevation_map.resolution", self.resolution)?;
        require_positive("elevation_map.length_in_x", self.length_in_x)?;
        require_positive("elevation_map.length_in_y", self.length_in_y)?;
        require_positive("elevation_map.min_variance", self.min_variance)?;
        require_positive("elevation_map.max_variance", self.max_variance)?;
        if self.max_variance <= self.min_variance {
            return Err(LabelingError::InvalidParameter {
                name: "elevation_map.max_variance",
                value: self.max_variance.to_string(),
                reason: "must be greater than min_variance",
            });
        }
        require_positive("elevation_map.mahalanobis_distance_threshold", self.mahalanobis_distance_threshold)?;
        require_non_negative("elevation_map.multi_height_noise", self.multi_height_noise)?;
        self.sensor_processor.validate()
    }
}

/// What happened to one measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellUpdate {
    /// The cell had no (trusted) height; the measurement became its estimate.
    Initialized,
    /// Passed the Mahalanobis gate and was Kalman-fused.
    Fused,
    /// Failed the gate, same scan, higher: replaced the estimate.
    ReplacedByHigher,
    /// Failed the gate, same scan, lower: ignored.
    IgnoredLower,
    /// Failed the gate against an earlier scan: rejected, variance widened.
    RejectedOutlier,
}

/// Counts of what one scan did to the map.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct IntegrationStats {
    pub outside_map: usize,
    pub invalid: usize,
    pub initialized: usize,
    pub fused: usize,
    pub replaced_by_higher: usize,
    pub ignored_lower: usize,
    pub rejected_outliers: usize,
}

impl IntegrationStats {
    fn record(&mut self, update: CellUpdate) {
        match update {
            CellUpdate::Initialized => self.initialized += 1,
            CellUpdate::Fused => self.fused += 1,
            CellUpdate::ReplacedByHigher => self.replaced_by_higher += 1,
            CellUpdate::IgnoredLower => self.ignored_lower += 1,
            CellUpdate::RejectedOutlier => self.rejected_outliers += 1,
        }
    }
}

/// The elevation map.
#[derive(Clone, Debug)]
pub struct ElevationMap {
    params: ElevationMapParams,
    geometry: GridGeometry,
    /// Height per cell; NaN = never observed.
    elevation: Vec<f64>,
    /// Height variance per cell; +inf = no trusted height.
    variance: Vec<f64>,
    /// Scan number that last changed the cell (0 = never).
    last_scan: Vec<u32>,
    scan_number: u32,
}

impl ElevationMap {
    /// An empty map centred on `center` (map-frame x, y).
    pub fn new(params: ElevationMapParams, center: [f64; 2]) -> Result<Self> {
        params.validate()?;
        let geometry = GridGeometry::centered(center, [params.length_in_x, params.length_in_y], params.resolution)?;
        let n = geometry.len();
        Ok(ElevationMap {
            params,
            geometry,
            elevation: vec![f64::NAN; n],
            variance: vec![f64::INFINITY; n],
            last_scan: vec![0; n],
            scan_number: 0,
        })
    }

    pub fn params(&self) -> &ElevationMapParams {
        &self.params
    }

    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// Number of scans integrated (or begun with [`ElevationMap::begin_scan`]).
    pub fn scan_count(&self) -> u32 {
        self.scan_number
    }

    /// Height and variance of the cell containing `(x, y)`; `None` outside or never observed.
    pub fn cell(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        let i = self.geometry.index_of(x, y)?;
        self.elevation[i].is_finite().then(|| (self.elevation[i], self.variance[i]))
    }

    /// Heights as an `f32` layer (NaN = unknown), the input of the filters.
    pub fn elevation_layer(&self) -> GridLayer {
        let values = self.elevation.iter().map(|&h| h as f32).collect();
        GridLayer::from_sized(self.geometry, values)
    }

    /// Variances as an `f32` layer (NaN where the height is unknown, +inf where untrusted).
    pub fn variance_layer(&self) -> GridLayer {
        let values = self
            .elevation
            .iter()
            .zip(&self.variance)
            .map(|(h, &v)| if h.is_finite() { v as f32 } else { f32::NAN })
            .collect();
        GridLayer::from_sized(self.geometry, values)
    }

    /// Forget every height.
    pub fn clear(&mut self) {
        self.elevation.fill(f64::NAN);
        self.variance.fill(f64::INFINITY);
        self.last_scan.fill(0);
    }

    /// Move the map so it is centred on `center`, keeping the overlapping cells.
    pub fn recenter(&mut self, center: [f64; 2]) {
        if !(center[0].is_finite() && center[1].is_finite()) {
            return;
        }
        let moved = self.geometry.recentered(center);
        if moved == self.geometry {
            return;
        }
        let res = self.geometry.resolution();
        let [nx, ny] = self.geometry.size();
        let shift = |axis: usize| ((moved.min_corner()[axis] - self.geometry.min_corner()[axis]) / res).round() as i64;
        let (sx, sy) = (shift(0), shift(1));
        let n = self.geometry.len();
        let mut elevation = vec![f64::NAN; n];
        let mut variance = vec![f64::INFINITY; n];
        let mut last_scan = vec![0; n];
        // New cell (ix, iy) is old cell (ix + sx, iy + sy); copy the overlapping run of each row.
        let x_from = (-sx).clamp(0, nx as i64) as usize;
        let x_to = (nx as i64 - sx).clamp(0, nx as i64) as usize;
        for iy in 0..ny {
            let old_y = iy as i64 + sy;
            if old_y < 0 || old_y >= ny as i64 || x_from >= x_to {
                continue;
            }
            let dst = iy * nx;
            let src = (old_y as usize * nx) as i64 + sx;
            let (d0, d1) = (dst + x_from, dst + x_to);
            let (s0, s1) = ((src + x_from as i64) as usize, (src + x_to as i64) as usize);
            elevation[d0..d1].copy_from_slice(&self.elevation[s0..s1]);
            variance[d0..d1].copy_from_slice(&self.variance[s0..s1]);
            last_scan[d0..d1].copy_from_slice(&self.last_scan[s0..s1]);
        }
        self.geometry = moved;
        self.elevation = elevation;
        self.variance = variance;
        self.last_scan = last_scan;
    }

    /// Integrate one scan: its map-frame points seen from `scan.origin`.
    ///
    /// A robot-centric map is first re-centred on the sensor origin.
    pub fn integrate_scan(&mut self, scan: &Scan) -> IntegrationStats {
        if self.params.robot_centric {
            self.recenter([scan.origin[0], scan.origin[1]]);
        }
        self.integrate_points(&scan.map_points(), scan.origin)
    }

    /// Integrate map-frame points as one scan, without re-centring.
    pub fn integrate_points(&mut self, points: &[[f32; 3]], sensor_origin: [f64; 3]) -> IntegrationStats {
        self.begin_scan();
        let mut stats = IntegrationStats::default();
        for p in points {
            let p = [p[0] as f64, p[1] as f64, p[2] as f64];
            let variance = self.params.sensor_processor.height_variance(p, sensor_origin);
            match self.add_measurement(p[0], p[1], p[2], variance) {
                Ok(Some(update)) => stats.record(update),
                Ok(None) => stats.outside_map += 1,
                Err(_) => stats.invalid += 1,
            }
        }
        stats
    }

    /// Start a new scan: later measurements count as "the same scan" until the next call.
    pub fn begin_scan(&mut self) {
        self.scan_number = self.scan_number.wrapping_add(1).max(1);
    }

    /// Add one height measurement with its variance to the current scan.
    ///
    /// Returns `Ok(None)` when `(x, y)` is outside the map and an error for a
    /// non-finite coordinate or a negative / NaN variance.
    pub fn add_measurement(&mut self, x: f64, y: f64, z: f64, variance: f64) -> Result<Option<CellUpdate>> {
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            return Err(LabelingError::InvalidParameter {
                name: "measurement",
                value: format!("({x}, {y}, {z})"),
                reason: "coordinates must be finite",
            });
        }
        if variance.is_nan() || variance < 0.0 {
            return Err(LabelingError::InvalidParameter {
                name: "measurement variance",
                value: variance.to_string(),
                reason: "must be >= 0",
            });
        }
        let Some(i) = self.geometry.index_of(x, y) else {
            return Ok(None);
        };
        Ok(Some(self.update_cell(i, z, variance)))
    }

    fn update_cell(&mut self, i: usize, z: f64, measured_variance: f64) -> CellUpdate {
        let min_variance = self.params.min_variance;
        let gate = self.params.mahalanobis_distance_threshold;
        let multi_height_noise = self.params.multi_height_noise;
        let measured_variance = self.clamped(measured_variance.max(min_variance));
        let (h, var) = (self.elevation[i], self.variance[i]);
        let same_scan = self.last_scan[i] == self.scan_number;

        if !h.is_finite() || !var.is_finite() {
            self.set_cell(i, z, measured_variance);
            return CellUpdate::Initialized;
        }
        if (z - h).abs() > gate * var.sqrt() {
            if same_scan {
                if z > h {
                    self.set_cell(i, z, measured_variance);
                    return CellUpdate::ReplacedByHigher;
                }
                return CellUpdate::IgnoredLower;
            }
            self.variance[i] = self.clamped(var + multi_height_noise);
            return CellUpdate::RejectedOutlier;
        }
        let sum = var + measured_variance;
        let fused_h = (measured_variance * h + var * z) / sum;
        let fused_var = self.clamped((var * measured_variance / sum).max(min_variance));
        self.set_cell(i, fused_h, fused_var);
        CellUpdate::Fused
    }

    fn set_cell(&mut self, i: usize, h: f64, var: f64) {
        self.elevation[i] = h;
        self.variance[i] = var;
        self.last_scan[i] = self.scan_number;
    }

    /// The upper clamp: too large a variance means "no trusted height".
    fn clamped(&self, var: f64) -> f64 {
        if var > self.params.max_variance {
            f64::INFINITY
        } else {
            var
        }
    }
}
