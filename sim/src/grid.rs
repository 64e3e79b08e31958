//! A uniform 2-D grid over the ground plane: cells visited by a ray (2-D DDA)
//! and per-cell lists of the objects overlapping them, for culling.

/// Geometry of a grid of `nx × ny` square cells starting at `min`.
#[derive(Clone, Debug)]
pub(crate) struct GridGeometry {
    pub min: [f64; 2],
    pub cell: f64,
    pub nx: usize,
    pub ny: usize,
}

impl GridGeometry {
    /// The smallest grid of `cell`-sized cells covering `[min, max]`.
    pub(crate) fn covering(min: [f64; 2], max: [f64; 2], cell: f64) -> Self {
        let nx = (((max[0] - min[0]) / cell).ceil() as usize).max(1);
        let ny = (((max[1] - min[1]) / cell).ceil() as usize).max(1);
        GridGeometry { min, cell, nx, ny }
    }

    pub(crate) fn max(&self) -> [f64; 2] {
        [self.min[0] + self.nx as f64 * self.cell, self.min[1] + self.ny as f64 * self.cell]
    }

    /// Cell column and row of `p`, clamped into the grid.
    pub(crate) fn cell_of(&self, x: f64, y: f64) -> (usize, usize) {
        let ix = ((x - self.min[0]) / self.cell).floor().clamp(0.0, (self.nx - 1) as f64) as usize;
        let iy = ((y - self.min[1]) / self.cell).floor().clamp(0.0, (self.ny - 1) as f64) as usize;
        (ix, iy)
    }

    /// Indices of the cells overlapping the rectangle `[lo, hi]`.
    pub(crate) fn cells_overlapping(&self, lo: [f64; 2], hi: [f64; 2]) -> impl Iterator<Item = usize> + '_ {
        let (x0, y0) = self.cell_of(lo[0], lo[1]);
        let (x1, y1) = self.cell_of(hi[0], hi[1]);
        (y0..=y1).flat_map(move |iy| (x0..=x1).map(move |ix| iy * self.nx + ix))
    }

    /// Visits the cells the ray `o + t·d`, `t ∈ [0, t_max]`, passes in order, with
    /// the `t` interval spent in each; `visit` returns false to stop.
    pub(crate) fn traverse(
        &self,
        o: [f64; 3],
        d: [f64; 3],
        t_max: f64,
        mut visit: impl FnMut(usize, f64, f64) -> bool,
    ) {
        let max = self.max();
        let (mut t_enter, mut t_exit) = (0.0f64, t_max);
        for axis in 0..2 {
            if d[axis].abs() < 1e-15 {
                if o[axis] < self.min[axis] || o[axis] > max[axis] {
                    return;
                }
            } else {
                let ta = (self.min[axis] - o[axis]) / d[axis];
                let tb = (max[axis] - o[axis]) / d[axis];
                t_enter = t_enter.max(ta.min(tb));
                t_exit = t_exit.min(ta.max(tb));
            }
        }
        if t_enter >= t_exit {
            return;
        }
        let (mut ix, mut iy) = self.cell_of(o[0] + t_enter * d[0], o[1] + t_enter * d[1]);
        let axis_setup = |o: f64, d: f64, i: usize, min: f64| -> (i64, f64, f64) {
            if d > 0.0 {
                (1, (min + (i + 1) as f64 * self.cell - o) / d, self.cell / d)
            } else if d < 0.0 {
                (-1, (min + i as f64 * self.cell - o) / d, -self.cell / d)
            } else {
                (0, f64::INFINITY, f64::INFINITY)
            }
        };
        let (step_x, mut next_x, delta_x) = axis_setup(o[0], d[0], ix, self.min[0]);
        let (step_y, mut next_y, delta_y) = axis_setup(o[1], d[1], iy, self.min[1]);
        let mut t = t_enter;
        loop {
            let t_leave = next_x.min(next_y).min(t_exit);
            if !visit(iy * self.nx + ix, t, t_leave) || t_leave >= t_exit {
                return;
            }
            t = t_leave;
            if next_x <= next_y {
                let n = ix as i64 + step_x;
                if n < 0 || n >= self.nx as i64 {
                    return;
                }
                ix = n as usize;
                next_x += delta_x;
            } else {
                let n = iy as i64 + step_y;
                if n < 0 || n >= self.ny as i64 {
                    return;
                }
                iy = n as usize;
                next_y += delta_y;
            }
        }
    }
}

/// Per-cell lists of item indices (compressed rows).
#[derive(Clone, Debug)]
pub(crate) struct CullGrid {
    pub geometry: GridGeometry,
    starts: Vec<u32>,
    items: Vec<u32>,
}

impl CullGrid {
    /// Lists item `i` in every cell its footprint `boxes[i] = (lo, hi)` overlaps.
    pub(crate) fn build(geometry: GridGeometry, boxes: &[([f64; 2], [f64; 2])]) -> Self {
        let cells = geometry.nx * geometry.ny;
        let mut counts = vec![0u32; cells + 1];
        for (lo, hi) in boxes {
            for c in geometry.cells_overlapping(*lo, *hi) {
                counts[c + 1] += 1;
            }
        }
        for c in 0..cells {
            counts[c + 1] += counts[c];
        }
        let mut fill = counts.clone();
        let mut items = vec![0u32; counts[cells] as usize];
        for (i, (lo, hi)) in boxes.iter().enumerate() {
            for c in geometry.cells_overlapping(*lo, *hi) {
                items[fill[c] as usize] = i as u32;
                fill[c] += 1;
            }
        }
        CullGrid { geometry, starts: counts, items }
    }

    pub(crate) fn in_cell(&self, cell: usize) -> &[u32] {
        &self.items[self.starts[cell] as usize..self.starts[cell + 1] as usize]
    }

    /// Items whose footprint may overlap `[lo, hi]`, each once, in index order.
    pub(crate) fn near(&self, lo: [f64; 2], hi: [f64; 2]) -> Vec<u32> {
        let mut out: Vec<u32> =
            self.geometry.cells_overlapping(lo, hi).flat_map(|c| self.in_cell(c)).copied().collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Items whose footprint may overlap `[lo, hi]`, without allocating; an item
    /// spanning several cells comes once per cell (fine for "any" and "min" queries).
    pub(crate) fn near_with_repeats(&self, lo: [f64; 2], hi: [f64; 2]) -> impl Iterator<Item = u32> + '_ {
        self.geometry.cells_overlapping(lo, hi).flat_map(|c| self.in_cell(c)).copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn traversal_visits_consecutive_cells_with_contiguous_intervals() {
        let g = GridGeometry::covering([-10.0, -10.0], [10.0, 10.0], 2.0);
        let mut visited = Vec::new();
        g.traverse([-9.0, -9.5, 0.0], [0.8, 0.6, 0.0], 100.0, |c, t0, t1| {
            visited.push((c, t0, t1));
            true
        });
        assert!(visited.len() > 10);
        for w in visited.windows(2) {
            assert!((w[0].2 - w[1].1).abs() < 1e-12);
            let (a, b) = (w[0].0, w[1].0);
            let (ax, ay, bx, by) = (a % g.nx, a / g.nx, b % g.nx, b / g.nx);
            assert_eq!(ax.abs_diff(bx) + ay.abs_diff(by), 1);
        }
        let mut vertical = 0;
        g.traverse([1.0, 1.0, 5.0], [0.0, 0.0, -1.0], 3.0, |_, t0, t1| {
            vertical += 1;
            assert_eq!((t0, t1), (0.0, 3.0));
            true
        });
        assert_eq!(vertical, 1);
    }

    #[test]
    fn cull_grid_lists_items_where_they_are() {
        let g = GridGeometry::covering([0.0, 0.0], [10.0, 10.0], 1.0);
        let grid = CullGrid::build(g, &[([0.5, 0.5], [2.5, 0.7]), ([8.0, 8.0], [8.5, 8.5])]);
        assert_eq!(grid.in_cell(0), &[0]);
        assert_eq!(grid.in_cell(2), &[0]);
        assert!(grid.in_cell(3).is_empty());
        assert_eq!(grid.near([7.0, 7.0], [9.0, 9.0]), vec![1]);
        assert_eq!(grid.near([0.0, 0.0], [9.0, 9.0]), vec![0, 1]);
    }
}
