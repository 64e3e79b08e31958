//! Top-down PNG of one layer, drawn with [`crate::render::TopDown`] at the
//! map's resolution (one pixel per cell column, the highest drawn cell wins),
//! enlarged with a legend and a scale bar ([`crate::figure`]).
//!
//! `--field occupancy`: occupied cells coloured by height (jet, lowest blue);
//! `class`: occupied cells in the palette's class colour; `mean` / `variance`:
//! every known cell, coloured as in the `.ot` export.

use std::path::Path;

use anyhow::{bail, Result};
use mlmap_core::{CellIndex, CellKind, CellState, CellValue, Layer, LayerGrid, Map};

use super::octree::{colour_fn, range};
use super::palette::Palette;
use super::{known_cells, Field};
use crate::figure::{figure, Legend};
use crate::render::{jet, red_green, save, TopDown};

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
    save(&figure(&img, res, &legend(layer, field, &drawn, palette, [min[2], max[2]])), out)?;
    Ok(drawn.len())
}

/// What the colours of [`colour_fn`] (or the height colouring) mean; the
/// ranges are those `colour_fn` takes from the same cells.
fn legend(
    layer: &dyn Layer,
    field: Field,
    drawn: &[&(CellIndex, CellValue)],
    palette: Option<&Palette>,
    heights: [f64; 2],
) -> Legend {
    let kind = layer.cell_kind();
    let values = || drawn.iter().map(|(_, v)| v);
    let scale = |title: &str, (lo, hi): (f64, f64), colour: fn(f64) -> [u8; 3]| Legend::Scale {
        title: title.to_string(),
        lo,
        hi,
        colour,
    };
    match (field, &kind) {
        (Field::Occupancy, _) => scale("height (m)", (heights[0], heights[1]), jet),
        (Field::Class, _) => {
            let mut classes: Vec<u32> = values().filter_map(|v| v.class).collect();
            classes.sort_unstable();
            classes.dedup();
            let names = layer.class_names();
            let name = |c: u32| {
                palette
                    .and_then(|p| p.names.get(c as usize))
                    .or(names.get(c as usize))
                    .cloned()
                    .unwrap_or_else(|| format!("class {c}"))
            };
            let colour = |c: u32| palette.map(|p| p.color(c)).unwrap_or([255, 255, 255]);
            Legend::Classes(classes.into_iter().map(|c| (name(c), colour(c))).collect())
        }
        (Field::Mean, CellKind::Probability { of }) => scale(&format!("P({of})"), (0.0, 1.0), red_green),
        (Field::Mean, k) if k.has_occupancy() => scale("P(occupied)", (0.0, 1.0), jet),
        (Field::Mean, _) => scale(&format!("{} mean", layer.name()), range(values().filter_map(|v| v.p)), jet),
        (Field::Variance, _) => {
            let (_, hi) = range(values().filter_map(|v| v.variance));
            scale("variance", (0.0, hi), jet)
        }
    }
}
