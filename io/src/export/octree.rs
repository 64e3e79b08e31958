//! Building OctoMap trees from a layer's known cells.
//!
//! The lattices coincide: an mlmap cell `m` covers `[m·res, (m+1)·res)` and
//! OctoMap's voxel key `k = floor(x / res) + 2^15` covers the same interval, both
//! centred at `(m + ½)·res`, so each cell is set through its centre.

use anyhow::{bail, Result};
use mlmap_core::{CellIndex, CellKind, CellState, CellValue, Geometry, Layer, LayerGrid, Map};
use octomap_bridge::{ColorOcTree, OcTree, SensorModel};

use super::palette::Palette;
use super::{known_cells, Field};
use crate::render::{jet, red_green};

/// OctoMap's default clamping thresholds `(min, max)`, as probabilities.
pub const OCCUPANCY_CLAMP: (f64, f64) = (0.1192, 0.971);

/// Smallest |log-odds| written, so that a cell keeps its state in OctoMap
/// (which calls a node occupied when its log-odds ≥ 0).
const MIN_ABS_LOG_ODDS: f64 = 1e-3;

/// `ln(p / (1 − p))` with `p` clamped to OctoMap's default clamping thresholds.
pub fn log_odds_of(p: f64) -> f32 {
    let (lo, hi) = OCCUPANCY_CLAMP;
    let p = if p.is_nan() { 0.5 } else { p.clamp(lo, hi) };
    (p / (1.0 - p)).ln() as f32
}

/// A layer's free/occupied call for a cell and the log-odds to store, or
/// `None` where the layer has no free/occupied notion or the cell is unknown.
pub fn occupancy_call(layer: &dyn Layer, value: &CellValue) -> Option<(bool, f32)> {
    let occupied = match value.state {
        CellState::Occupied => true,
        CellState::Free => false,
        _ => return None,
    };
    let p = match layer.cell_kind() {
        CellKind::Categorical { .. } => {
            let probs = value.probabilities.as_ref()?;
            let free = f64::from(*probs.first()?);
            let best = probs[1..].iter().copied().fold(0.0f32, f32::max) as f64;
            // Odds of the winning occupied class against free space, as a probability.
            if free + best > 0.0 {
                best / (free + best)
            } else {
                0.5
            }
        }
        _ => f64::from(value.p?),
    };
    let mut l = log_odds_of(p) as f64;
    let (min_l, max_l) = (log_odds_of(0.0) as f64, log_odds_of(1.0) as f64);
    if occupied {
        l = l.clamp(MIN_ABS_LOG_ODDS, max_l);
    } else {
        l = l.clamp(min_l, -MIN_ABS_LOG_ODDS);
    }
    Some((occupied, l as f32))
}

fn check_model(tree_model: SensorModel) -> SensorModel {
    // A new tree has OctoMap's defaults; the thresholds above assume them.
    debug_assert!((tree_model.clamping_thres_min - OCCUPANCY_CLAMP.0).abs() < 1e-4);
    tree_model
}

/// An `OcTree` of the layer's FREE and OCCUPIED cells (occupancy or semantic layers).
pub fn occupancy_tree(
    resolution: f64,
    layer: &dyn Layer,
    cells: &[(CellIndex, CellValue)],
    geo: &Geometry,
) -> Result<OcTree> {
    if !layer.cell_kind().has_occupancy() {
        bail!(
            "layer `{}` ({}) has no free/occupied state; export an occupancy or semantic layer, or use --format ot with --field mean|variance",
            layer.name(),
            layer.kind()
        );
    }
    let mut tree = OcTree::new(resolution)?;
    check_model(tree.sensor_model());
    for (cell, value) in cells {
        if let Some((_, l)) = occupancy_call(layer, value) {
            let [x, y, z] = geo.cell_center(*cell);
            tree.set_node_log_odds(x, y, z, l)?;
        }
    }
    tree.update_inner_occupancy();
    Ok(tree)
}

/// The `OcTree` of a map layer's FREE and OCCUPIED cells: what `.bt` exports write and
/// what the nodes publish as `octomap_msgs/Octomap`.
pub fn layer_occupancy_tree(map: &Map, layer: &dyn Layer, grid: &LayerGrid) -> Result<OcTree> {
    let cells = known_cells(map, layer, grid);
    occupancy_tree(map.geometry().resolution(), layer, &cells, map.geometry())
}

/// A `ColorOcTree` of the layer's known cells, coloured by `field`.
pub fn color_tree(
    resolution: f64,
    layer: &dyn Layer,
    field: Field,
    cells: &[(CellIndex, CellValue)],
    geo: &Geometry,
    palette: Option<&Palette>,
) -> Result<ColorOcTree> {
    let colour = colour_fn(layer, field, cells, palette)?;
    let mut tree = ColorOcTree::new(resolution)?;
    check_model(tree.sensor_model());
    let occupied_l = log_odds_of(1.0);
    for (cell, value) in cells {
        let Some(rgb) = colour(value) else { continue };
        // Layers without a free/occupied notion: their known cells are surfaces.
        let l = match occupancy_call(layer, value) {
            Some((_, l)) => l,
            None if value.state == CellState::Observed => occupied_l,
            None => continue,
        };
        let [x, y, z] = geo.cell_center(*cell);
        tree.set_node_log_odds(x, y, z, l)?;
        tree.set_node_color(x, y, z, rgb)?;
    }
    tree.update_inner_occupancy();
    Ok(tree)
}

/// Colours a cell value (`None`: the cell has no such value).
pub(crate) type ColourFn<'a> = Box<dyn Fn(&CellValue) -> Option<[u8; 3]> + 'a>;

/// The colour of a cell value under `field` (`None`: the cell has no such value).
pub(crate) fn colour_fn<'a>(
    layer: &dyn Layer,
    field: Field,
    cells: &[(CellIndex, CellValue)],
    palette: Option<&'a Palette>,
) -> Result<ColourFn<'a>> {
    let kind = layer.cell_kind();
    Ok(match field {
        Field::Occupancy => Box::new(|v: &CellValue| match v.state {
            CellState::Occupied => Some([0, 0, 255]),
            CellState::Free => Some([200, 200, 200]),
            _ => None,
        }),
        Field::Class => {
            let Some(palette) = palette else { bail!("--field class needs a palette") };
            if !kind.is_categorical() {
                bail!("layer `{}` ({}) has no classes; use --field mean or variance", layer.name(), layer.kind());
            }
            Box::new(move |v: &CellValue| v.class.map(|c| palette.color(c)))
        }
        Field::Mean if matches!(kind, CellKind::Probability { .. }) => {
            Box::new(|v: &CellValue| v.p.map(|p| red_green(p as f64)))
        }
        Field::Mean => {
            let (lo, hi) = range(cells.iter().filter_map(|(_, v)| v.p));
            let (lo, hi) = if kind.has_occupancy() { (0.0, 1.0) } else { (lo, hi) };
            Box::new(move |v: &CellValue| v.p.map(|p| jet(normalise(p as f64, lo, hi))))
        }
        Field::Variance => {
            let (_, hi) = range(cells.iter().filter_map(|(_, v)| v.variance));
            Box::new(move |v: &CellValue| v.variance.map(|x| jet(normalise(x as f64, 0.0, hi))))
        }
    })
}

pub(crate) fn range(values: impl Iterator<Item = f32>) -> (f64, f64) {
    values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v as f64), hi.max(v as f64)))
}

fn normalise(v: f64, lo: f64, hi: f64) -> f64 {
    if hi > lo {
        (v - lo) / (hi - lo)
    } else {
        0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_odds_are_clamped_to_octomaps_thresholds() {
        assert!((log_odds_of(0.5)).abs() < 1e-7);
        assert!((log_odds_of(1.0) - 3.5).abs() < 0.02);
        assert!((log_odds_of(0.0) + 2.0).abs() < 0.01);
        assert!((log_odds_of(0.7) as f64 - (0.7f64 / 0.3).ln()).abs() < 1e-6);
    }
}
