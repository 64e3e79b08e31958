//! Exports of a map (`mlmap export`): OctoMap `.bt` / `.ot` trees, PLY point
//! clouds of cell centres and top-down PNG images.
//!
//! Which layer and what it shows:
//! - `.bt` (OctoMap binary, free/occupied only): an occupancy layer, or a
//!   semantic layer's free (class 0) / occupied state. Default layer: the first
//!   occupancy layer, else the first semantic layer.
//! - `.ot` (OctoMap full tree): an occupancy layer → `OcTree` with log-odds from
//!   the posterior; a semantic layer → `ColorOcTree` coloured by the label set's
//!   palette (or `--field occupancy` for a plain `OcTree`); a traversability or
//!   Gaussian layer → `ColorOcTree` of its known cells coloured by the posterior
//!   mean (`--field mean`, red→green for traversability, jet for Gaussian fields)
//!   or its variance (`--field variance`, jet from 0 to the largest variance).
//! - `.ply`: every cell known in any layer (or in `--layer`), with per-layer fields.
//! - `.png`: a top-down view of one layer (the highest known cell per column).
//!
//! Only FREE and OCCUPIED cells enter an occupancy tree; UNKNOWN cells are left out.
//! Log-odds are `ln(p / (1 − p))` with `p` clamped to OctoMap's default clamping
//! thresholds (0.1192, 0.971); a cell's state is kept even where `p` and OctoMap's
//! 0.5 threshold disagree (log-odds pushed just past 0). For a semantic layer
//! `p / (1 − p)` is the odds of the most probable occupied class against class 0.
//!
//! Palettes come from label-set files (`config/labels/*.yaml`), chosen by
//! `--labels NAME` (a built-in name, a file, or `config/labels/NAME.yaml`); without
//! it, the label set whose class names are the layer's class names, else the only
//! label set with the layer's class count (an error names the candidates when that
//! is ambiguous).

mod octree;
mod palette;
mod ply;
mod png;

use std::collections::BTreeSet;
use std::path::Path;
use std::str::FromStr;

use anyhow::{anyhow, bail, Result};
use mlmap_core::{CellIndex, CellKind, CellState, CellValue, Layer, LayerGrid, Map};
use serde::Serialize;

pub use octree::{color_tree, layer_occupancy_tree, log_odds_of, occupancy_call, occupancy_tree, OCCUPANCY_CLAMP};
pub use palette::{resolve_palette, Palette};
pub use ply::write_ply;
pub use png::render_png;

/// Output format of `mlmap export`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    Bt,
    Ot,
    Ply,
    Png,
}

impl FromStr for Format {
    type Err = anyhow::Error;
    fn from_str(s: &str) -> Result<Self> {
        Ok(match s {
            "bt" => Format::Bt,
            "ot" => Format::Ot,
            "ply" => Format::Ply,
            "png" => Format::Png,
            other => bail!("unknown export format `{other}` (known: bt, ot, ply, png)"),
        })
    }
}

/// What the exported cells carry (`--field`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Field {
    /// Free/occupied with log-odds (occupancy and semantic layers).
    Occupancy,
    /// The most probable class, coloured by the palette (semantic layers).
    Class,
    /// The posterior mean (P(occupied), P(traversable), the field mean).
    Mean,
    /// The posterior variance.
    Variance,
}

impl FromStr for Field {
    type Err = anyhow::Error;
    fn from_str(s: &str) -> Result<Self> {
        Ok(match s {
            "occupancy" => Field::Occupancy,
            "class" => Field::Class,
            "mean" => Field::Mean,
            "variance" => Field::Variance,
            other => bail!("unknown field `{other}` (known: occupancy, class, mean, variance)"),
        })
    }
}

/// Options of one export.
#[derive(Clone, Debug, Default)]
pub struct ExportOptions {
    /// Layer to export (default: see the module documentation).
    pub layer: Option<String>,
    /// What the cells show (default: by the layer's kind).
    pub field: Option<Field>,
    /// Label set for palettes (default: chosen from the layer's class names).
    pub labels: Option<String>,
}

/// What an export wrote.
#[derive(Clone, Debug, Serialize)]
pub struct ExportReport {
    pub format: Format,
    pub path: String,
    /// The exported layer (`None` for a PLY of all layers).
    pub layer: Option<String>,
    pub field: Option<Field>,
    /// Tree leaves, PLY points or PNG pixels with a value.
    pub items: usize,
    /// Label set whose palette was used, if any.
    pub palette: Option<String>,
}

/// The default field of a layer's cells.
pub fn default_field(kind: &CellKind) -> Field {
    match kind {
        CellKind::Categorical { .. } => Field::Class,
        CellKind::Occupancy => Field::Occupancy,
        CellKind::Probability { .. } | CellKind::ScalarField { .. } => Field::Mean,
    }
}

/// A test of a layer's cells, to choose a default layer.
pub type Prefer = fn(&CellKind) -> bool;

/// Occupancy layers.
pub fn is_occupancy(kind: &CellKind) -> bool {
    *kind == CellKind::Occupancy
}

/// Resolves the layer to export: `name`, else the first layer passing the
/// first test of `prefer` that any layer passes, else the first layer.
pub fn pick_layer<'m>(map: &'m Map, name: Option<&str>, prefer: &[Prefer]) -> Result<(&'m dyn Layer, &'m LayerGrid)> {
    if let Some(n) = name {
        return map
            .layer(n)
            .ok_or_else(|| anyhow!("the map has no layer `{n}` (layers: {})", map.layer_names().join(", ")));
    }
    for wanted in prefer {
        if let Some(found) = map.layers().find(|(l, _)| wanted(&l.cell_kind())) {
            return Ok(found);
        }
    }
    map.layers().next().ok_or_else(|| anyhow!("the map has no layers"))
}

/// Every known cell of a layer with its value, in cell-index order.
pub fn known_cells(map: &Map, layer: &dyn Layer, grid: &LayerGrid) -> Vec<(CellIndex, CellValue)> {
    let geo = map.geometry();
    let mut cells: Vec<(CellIndex, CellValue)> = grid
        .iter()
        .flat_map(|(key, data)| {
            let b = key.coord();
            data.cells()
                .enumerate()
                .filter(move |(_, s)| layer.state(Some(s)) != CellState::Unknown)
                .map(move |(i, s)| (geo.cell_in_block(b, i), layer.value(Some(&s))))
        })
        .collect();
    cells.sort_unstable_by_key(|(c, _)| *c);
    cells
}

/// Cells known in any of the given layers, sorted.
pub fn known_in_any(map: &Map, layers: &[(&dyn Layer, &LayerGrid)]) -> Vec<CellIndex> {
    let geo = map.geometry();
    let mut set = BTreeSet::new();
    for (l, g) in layers {
        for (key, data) in g.iter() {
            let b = key.coord();
            for (i, s) in data.cells().enumerate() {
                if l.state(Some(&s)) != CellState::Unknown {
                    set.insert(geo.cell_in_block(b, i));
                }
            }
        }
    }
    set.into_iter().collect()
}

/// Writes `map` to `out` in `format`.
pub fn export(map: &Map, format: Format, options: &ExportOptions, out: &Path) -> Result<ExportReport> {
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| anyhow!("cannot create {}: {e}", parent.display()))?;
    }
    let path = out.display().to_string();
    match format {
        Format::Bt | Format::Ot => {
            let (layer, grid) = pick_layer(map, options.layer.as_deref(), &[is_occupancy, CellKind::is_categorical])?;
            let field = options.field.unwrap_or(if format == Format::Bt {
                Field::Occupancy
            } else {
                default_field(&layer.cell_kind())
            });
            if format == Format::Bt && field != Field::Occupancy {
                bail!("a .bt file holds occupancy only; --field {field:?} needs --format ot");
            }
            let (items, palette) = if field == Field::Occupancy {
                let mut tree = layer_occupancy_tree(map, layer, grid)?;
                let n = tree.num_leaves();
                if format == Format::Bt {
                    tree.write_bt(out)?;
                } else {
                    tree.write_ot(out)?;
                }
                (n, None)
            } else {
                let palette =
                    if field == Field::Class { Some(resolve_palette(layer, options.labels.as_deref())?) } else { None };
                let cells = known_cells(map, layer, grid);
                let res = map.geometry().resolution();
                let mut tree = color_tree(res, layer, field, &cells, map.geometry(), palette.as_ref())?;
                let n = tree.num_leaves();
                tree.write_ot(out)?;
                (n, palette.map(|p| p.name))
            };
            Ok(ExportReport { format, path, layer: Some(layer.name().to_string()), field: Some(field), items, palette })
        }
        Format::Ply => {
            let (items, palette) = write_ply(map, options.layer.as_deref(), options.labels.as_deref(), out)?;
            Ok(ExportReport { format, path, layer: options.layer.clone(), field: None, items, palette })
        }
        Format::Png => {
            let (layer, grid) = pick_layer(map, options.layer.as_deref(), &[CellKind::is_categorical, is_occupancy])?;
            let field = options.field.unwrap_or(default_field(&layer.cell_kind()));
            let palette =
                if field == Field::Class { Some(resolve_palette(layer, options.labels.as_deref())?) } else { None };
            let items = render_png(map, layer, grid, field, palette.as_ref(), out)?;
            Ok(ExportReport {
                format,
                path,
                layer: Some(layer.name().to_string()),
                field: Some(field),
                items,
                palette: palette.map(|p| p.name),
            })
        }
    }
}
