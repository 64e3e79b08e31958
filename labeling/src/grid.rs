//! The 2-D grid shared by the elevation map, the filters and the projection.
//!
//! Cell `(ix, iy)` covers `[min_x + ix·res, min_x + (ix+1)·res) × [min_y + iy·res, …)`
//! in the map frame; values are stored row by row (`iy · size_x + ix`). The
//! grid's axes are the map frame's axes (a robot-centric map translates with
//! the robot but never rotates, like the original elevation map).

use crate::error::{require_len, require_positive, LabelingError, Result};

/// Placement and size of a grid in the map frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridGeometry {
    min_corner: [f64; 2],
    resolution: f64,
    size: [usize; 2],
}

impl GridGeometry {
    /// A grid whose cell `(0, 0)` starts at `min_corner`, with `size` cells along x and y.
    pub fn new(min_corner: [f64; 2], resolution: f64, size: [usize; 2]) -> Result<Self> {
        require_positive("resolution", resolution)?;
        if !(min_corner[0].is_finite() && min_corner[1].is_finite()) {
            return Err(LabelingError::InvalidParameter {
                name: "min_corner",
                value: format!("{min_corner:?}"),
                reason: "must be finite",
            });
        }
        if size[0] == 0 || size[1] == 0 {
            return Err(LabelingError::InvalidParameter {
                name: "size",
                value: format!("{size:?}"),
                reason: "needs at least one cell along each axis",
            });
        }
        Ok(GridGeometry { min_corner, resolution, size })
    }

    /// A grid of about `length` metres centred on `center`.
    ///
    /// The corner is snapped to a multiple of the resolution so that two grids
    /// of the same resolution share cell boundaries; moving a robot-centric map
    /// is then a whole-cell shift and never resamples heights.
    pub fn centered(center: [f64; 2], length: [f64; 2], resolution: f64) -> Result<Self> {
        require_positive("resolution", resolution)?;
        require_positive("length_in_x", length[0])?;
        require_positive("length_in_y", length[1])?;
        let size =
            [((length[0] / resolution).round() as usize).max(1), ((length[1] / resolution).round() as usize).max(1)];
        let min_corner =
            [snapped_corner(center[0], size[0], resolution), snapped_corner(center[1], size[1], resolution)];
        Self::new(min_corner, resolution, size)
    }

    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// Number of cells along x and y.
    pub fn size(&self) -> [usize; 2] {
        self.size
    }

    /// Total number of cells.
    pub fn len(&self) -> usize {
        self.size[0] * self.size[1]
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Map-frame corner of cell `(0, 0)`.
    pub fn min_corner(&self) -> [f64; 2] {
        self.min_corner
    }

    /// Map-frame centre of the whole grid.
    pub fn center(&self) -> [f64; 2] {
        [
            self.min_corner[0] + 0.5 * self.size[0] as f64 * self.resolution,
            self.min_corner[1] + 0.5 * self.size[1] as f64 * self.resolution,
        ]
    }

    /// The cell containing the map-frame position, if inside the grid.
    pub fn cell_of(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let fx = ((x - self.min_corner[0]) / self.resolution).floor();
        let fy = ((y - self.min_corner[1]) / self.resolution).floor();
        // NaN fails both comparisons, so non-finite positions fall out here.
        if fx >= 0.0 && fy >= 0.0 && fx < self.size[0] as f64 && fy < self.size[1] as f64 {
            Some((fx as usize, fy as usize))
        } else {
            None
        }
    }

    /// Linear index of a cell (`iy · size_x + ix`).
    pub fn index(&self, ix: usize, iy: usize) -> usize {
        iy * self.size[0] + ix
    }

    /// Linear index of the cell containing the position, if inside the grid.
    pub fn index_of(&self, x: f64, y: f64) -> Option<usize> {
        self.cell_of(x, y).map(|(ix, iy)| self.index(ix, iy))
    }

    /// Map-frame centre of cell `(ix, iy)`.
    pub fn cell_center(&self, ix: usize, iy: usize) -> [f64; 2] {
        [
            self.min_corner[0] + (ix as f64 + 0.5) * self.resolution,
            self.min_corner[1] + (iy as f64 + 0.5) * self.resolution,
        ]
    }

    /// The same grid moved so that it is centred (snapped) on `center`.
    pub fn recentered(&self, center: [f64; 2]) -> GridGeometry {
        GridGeometry {
            min_corner: [
                snapped_corner(center[0], self.size[0], self.resolution),
                snapped_corner(center[1], self.size[1], self.resolution),
            ],
            ..*self
        }
    }
}

fn snapped_corner(center: f64, cells: usize, resolution: f64) -> f64 {
    let corner = center - 0.5 * cells as f64 * resolution;
    (corner / resolution).round() * resolution
}

/// One scalar value per cell; `NaN` means unknown.
#[derive(Clone, Debug, PartialEq)]
pub struct GridLayer {
    geometry: GridGeometry,
    values: Vec<f32>,
}

impl GridLayer {
    /// A layer with every cell set to `value` (use `f32::NAN` for "all unknown").
    pub fn filled(geometry: GridGeometry, value: f32) -> Self {
        GridLayer { geometry, values: vec![value; geometry.len()] }
    }

    /// A layer from row-major values (`iy · size_x + ix`).
    pub fn from_values(geometry: GridGeometry, values: Vec<f32>) -> Result<Self> {
        require_len("grid layer values", geometry.len(), values.len())?;
        Ok(GridLayer { geometry, values })
    }

    /// For values this crate computed from `geometry` itself, so the length is right by construction.
    pub(crate) fn from_sized(geometry: GridGeometry, values: Vec<f32>) -> Self {
        debug_assert_eq!(values.len(), geometry.len());
        GridLayer { geometry, values }
    }

    /// A layer whose value at each cell is `f(cell centre x, cell centre y)`.
    pub fn from_fn(geometry: GridGeometry, f: impl Fn(f64, f64) -> f32) -> Self {
        let [nx, ny] = geometry.size();
        let mut values = Vec::with_capacity(geometry.len());
        for iy in 0..ny {
            for ix in 0..nx {
                let [x, y] = geometry.cell_center(ix, iy);
                values.push(f(x, y));
            }
        }
        GridLayer { geometry, values }
    }

    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// Row-major values.
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    pub fn values_mut(&mut self) -> &mut [f32] {
        &mut self.values
    }

    pub fn into_values(self) -> Vec<f32> {
        self.values
    }

    /// Value of cell `(ix, iy)`; `None` outside the grid.
    pub fn get(&self, ix: usize, iy: usize) -> Option<f32> {
        let [nx, ny] = self.geometry.size();
        (ix < nx && iy < ny).then(|| self.values[self.geometry.index(ix, iy)])
    }

    /// Value at a map-frame position; `None` outside the grid (the value may be `NaN`).
    pub fn at_position(&self, x: f64, y: f64) -> Option<f32> {
        self.geometry.index_of(x, y).map(|i| self.values[i])
    }

    /// Number of cells with a known (finite) value.
    pub fn known_count(&self) -> usize {
        self.values.iter().filter(|v| v.is_finite()).count()
    }
}
