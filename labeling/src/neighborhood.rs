//! Circular cell neighbourhoods, the "area" over which every filter works.

use crate::grid::{GridGeometry, GridLayer};

/// Cell offsets `(dx, dy)` whose centres lie within `radius` of a cell's centre.
///
/// The cell itself is always included. Offsets are listed row by row so that
/// any sum over them is evaluated in a fixed order (deterministic output).
#[derive(Clone, Debug, PartialEq)]
pub struct CircleOffsets {
    offsets: Vec<(i32, i32)>,
}

impl CircleOffsets {
    pub fn new(radius: f64, resolution: f64) -> Self {
        let radius = if radius.is_finite() { radius.max(0.0) } else { 0.0 };
        // A tolerance of a millionth of a cell keeps cells exactly on the circle
        // (0.3 / 0.1 is 2.9999999999999996 in floating point).
        let cells = radius / resolution + 1e-6;
        let reach = cells.floor() as i32;
        let limit = cells * cells;
        let mut offsets = Vec::new();
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                if (dx * dx + dy * dy) as f64 <= limit {
                    offsets.push((dx, dy));
                }
            }
        }
        CircleOffsets { offsets }
    }

    pub fn offsets(&self) -> &[(i32, i32)] {
        &self.offsets
    }

    pub fn len(&self) -> usize {
        self.offsets.len()
    }

    pub fn is_empty(&self) -> bool {
        self.offsets.is_empty()
    }

    /// Calls `visit(linear index, dx, dy)` for each in-grid neighbour of `(ix, iy)`.
    #[inline]
    pub fn for_each_in_grid(
        &self,
        geometry: &GridGeometry,
        ix: usize,
        iy: usize,
        mut visit: impl FnMut(usize, i32, i32),
    ) {
        let [nx, ny] = geometry.size();
        for &(dx, dy) in &self.offsets {
            let x = ix as i64 + dx as i64;
            let y = iy as i64 + dy as i64;
            if x >= 0 && y >= 0 && (x as usize) < nx && (y as usize) < ny {
                visit(y as usize * nx + x as usize, dx, dy);
            }
        }
    }

    /// Relative positions `(dx·res, dy·res, h)` of the known neighbours of `(ix, iy)`.
    pub fn known_points(&self, layer: &GridLayer, ix: usize, iy: usize, out: &mut Vec<[f64; 3]>) {
        out.clear();
        let res = layer.geometry().resolution();
        let values = layer.values();
        self.for_each_in_grid(layer.geometry(), ix, iy, |i, dx, dy| {
            let h = values[i];
            if h.is_finite() {
                out.push([dx as f64 * res, dy as f64 * res, h as f64]);
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radius_just_above_one_cell_gives_the_plus_shape() {
        assert_eq!(CircleOffsets::new(0.12, 0.1).len(), 5);
        assert_eq!(CircleOffsets::new(0.05, 0.1).len(), 1);
        assert_eq!(CircleOffsets::new(0.3, 0.1).len(), 29);
    }
}
