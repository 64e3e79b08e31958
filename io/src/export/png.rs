//! Top-down PNG of one layer, drawn with [`crate::render::TopDown`] at the
//! map's resolution (one pixel per cell column, the highest drawn cell wins).
//!
//! `--field occupancy`: occupied cells coloured by height (jet, lowest blue);
//! `class`: occupied cells in the palette's class colour; `mean` / `variance`:
//! every known cell, coloured as in the `.ot` export.

use std::path::Path;

use anyhow::{bail, Result};
use mlmap_core::{CellState, Layer, LayerGrid, Map};

use super::octree::colour_fn;
use super::palette::Palette;
use super::{known_cells, Field};
use crate::render::{jet, save, TopDown};

/// Renders and saves the image; returns the number of cells drawn.
pub fn render_png(
    map: &Map,
    layer: &dyn Layer,
    grid: &LayerGrid,
    field: Field,
    palette: Option<&Palette>,
    out: &Path,
) -> Result<usize> {
    let geo = map.geometry();
    let cells = known_cells(map, layer, grid);
    let drawn: Vec<_> = match field {
        Field::Occupancy | Field::Class => {
            if field == Field::Occupancy && !layer.cell_kind().has_occupancy() {
                bail!("layer `{}` ({}) has no free/occupied state", layer.name(), layer.kind());
            }
            cells.iter().filter(|(_, v)| v.state == CellState::Occupied).collect()
        }
        _ => cells.iter().collect(),
    };
    if drawn.is_empty() {
        bail!("layer `{}` has no cells to draw", layer.name());
    }
    let centres: Vec<[f64; 3]> = drawn.iter().map(|(c, _)| geo.cell_center(*c)).collect();
    let (mut min, mut max) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in &centres {
        for a in 0..3 {
            min[a] = min[a].min(p[a]);
            max[a] = max[a].max(p[a]);
        }
    }
    let res = geo.resolution();
    let half = res / 2.0;
    let view = TopDown::new([min[0] - half, min[1] - half], [max[0] + half, max[1] + half], res);
    let img = if field == Field::Occupancy {
        let span = (max[2] - min[2]).max(f64::EPSILON);
        view.draw(centres.iter().map(|p| (*p, jet((p[2] - min[2]) / span))))
    } else {
        let colour = colour_fn(layer, field, &cells, palette)?;
        view.draw(centres.iter().zip(&drawn).filter_map(|(p, (_, v))| colour(v).map(|c| (*p, c))))
    };
    save(&img, out)?;
    Ok(drawn.len())
}
