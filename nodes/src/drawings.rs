//! Which marker topics a map's layers get and what each draws, by what the
//! layer's cells hold ([`CellKind`]), so a new layer kind is drawn without
//! changes here. The first layer's main topic keeps the original's name (the
//! configuration's `topic`, else the original default); the others are
//! `/<layer>_map`, with variance maps on `~<layer>_variance_map`.
//!
//! Drawings read the cells of one block at a time ([`block_cells`]), so live
//! markers are redrawn only where a scan changed the map. A drawn cell
//! carries the value its colour comes from; colours are given later, from the
//! drawing's current scale ([`Drawing::colour`]).

use mlmap::config::RawConfig;
use mlmap_core::{categorical_argmax, BlockKey, BlockStats, CellKind, CellState, Layer, Map, Posterior};
use mlmap_io::export::{resolve_palette, Palette};
use mlmap_io::render::jet;

use crate::markers::Cubes;

/// What one marker topic shows.
#[derive(Clone, Debug)]
pub enum Drawing {
    /// OCCUPIED cells in their class colours.
    Semantic(Palette),
    /// Cells with evidence, green above P = 0.5, red below.
    Binary,
    /// Known cells, jet colours of the mean.
    Field,
    /// Jet colours of the variance.
    Variance,
    /// OCCUPIED cells by height.
    Occupied,
    /// FREE cells, grey.
    Free,
}

/// A drawn cell: its centre and the value its colour comes from (class,
/// probability, mean, variance or height, by drawing).
pub type DrawnCell = ([f64; 3], f32);

/// One marker topic of a layer.
#[derive(Clone, Debug)]
pub struct PlannedTopic {
    pub layer: String,
    pub topic: String,
    pub drawing: Drawing,
}

/// A class palette for a layer of classes no label set describes: jet over the classes.
fn fallback_palette(classes: usize) -> Palette {
    let colors = (0..classes).map(|k| jet(k as f64 / (classes.max(2) - 1) as f64)).collect();
    Palette { name: "jet".into(), colors, names: Vec::new() }
}

/// The marker topics of every layer of `map`.
pub fn plan(map: &Map, cfg: &RawConfig) -> Vec<PlannedTopic> {
    let mut out = Vec::new();
    let label_set = cfg.get("label_set").and_then(|v| v.as_str());
    for (i, (layer, _)) in map.layers().enumerate() {
        let name = layer.name().to_string();
        let own = format!("/{name}_map");
        let main = |default: &str| if i == 0 { cfg.str_or("topic", default).to_string() } else { own.clone() };
        let variance = format!("~{name}_variance_map");
        let mut add = |topic: String, drawing: Drawing| out.push(PlannedTopic { layer: name.clone(), topic, drawing });
        match layer.cell_kind() {
            CellKind::Categorical { classes } => {
                let palette = resolve_palette(layer, label_set).unwrap_or_else(|e| {
                    rosrust::ros_warn!("layer `{name}`: {e}; colouring classes with jet");
                    fallback_palette(classes)
                });
                add(main("/semantic_map"), Drawing::Semantic(palette));
                add(variance, Drawing::Variance);
            }
            CellKind::Occupancy => {
                add(main("/occupied_cells_vis_array"), Drawing::Occupied);
                let free = cfg.get("topic_free").or(cfg.get("topic2")).and_then(|v| v.as_str());
                add(free.unwrap_or("/free_cells_vis_array").to_string(), Drawing::Free);
            }
            CellKind::ScalarField { .. } => {
                add(own.clone(), Drawing::Field);
                add(variance, Drawing::Variance);
            }
            CellKind::Probability { .. } => {
                add(own.clone(), Drawing::Binary);
                add(variance, Drawing::Variance);
            }
        }
    }
    out
}

/// What a drawing's colours are relative to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ScaleKind {
    /// Colours do not depend on the other cells.
    None,
    /// Jet over `[0, hi]` of the values drawn.
    FromZero,
    /// Jet (mean) or hue (height) over `[lo, hi]` of the values drawn.
    Range,
}

impl Drawing {
    pub fn scale_kind(&self) -> ScaleKind {
        match self {
            Drawing::Semantic(_) | Drawing::Binary | Drawing::Free => ScaleKind::None,
            Drawing::Variance => ScaleKind::FromZero,
            Drawing::Field | Drawing::Occupied => ScaleKind::Range,
        }
    }

    /// The colour of a cell of value `v` on `scale` (`lo`, `hi`).
    pub fn colour(&self, v: f32, scale: (f64, f64)) -> [f32; 4] {
        let (lo, hi) = scale;
        let t = if hi > lo { ((v as f64 - lo) / (hi - lo)).clamp(0.0, 1.0) } else { 0.0 };
        match self {
            Drawing::Semantic(palette) => rgb(palette.color(v as u32)),
            Drawing::Binary if v > 0.5 => [0.0, 1.0, 0.0, 1.0],
            Drawing::Binary => [1.0, 0.0, 0.0, 1.0],
            Drawing::Field | Drawing::Variance => rgb(jet(t)),
            Drawing::Occupied => hue((1.0 - t) * 0.8),
            Drawing::Free => [0.8, 0.8, 0.8, 1.0],
        }
    }
}

fn rgb(c: [u8; 3]) -> [f32; 4] {
    [c[0] as f32 / 255.0, c[1] as f32 / 255.0, c[2] as f32 / 255.0, 1.0]
}

/// A fully saturated colour of hue `h` in [0, 1].
fn hue(h: f64) -> [f32; 4] {
    let h6 = (h.rem_euclid(1.0)) * 6.0;
    let f = (h6 - h6.floor()) as f32;
    let (r, g, b) = match h6 as u32 {
        0 => (1.0, f, 0.0),
        1 => (1.0 - f, 1.0, 0.0),
        2 => (0.0, 1.0, f),
        3 => (0.0, 1.0 - f, 1.0),
        4 => (f, 0.0, 1.0),
        _ => (1.0, 0.0, 1.0 - f),
    };
    [r, g, b, 1.0]
}

/// The states of every cell of one block of `layer` (`None`: unallocated).
/// A cell with no statistics at all has the state of zero statistics, found
/// once: most cells of a block a scan reaches have none in most channels.
fn block_states(layer: &dyn Layer, block: Option<BlockStats>, cells: usize) -> Vec<CellState> {
    let Some(block) = block else { return vec![layer.state(None); cells] };
    let zero = layer.state(Some(&vec![0.0; block.channels()]));
    let mut any = vec![false; cells];
    for c in (0..block.channels()).filter(|&c| block.has_plane(c)) {
        for (a, &v) in any.iter_mut().zip(block.plane(c)) {
            *a |= v != 0.0;
        }
    }
    (0..cells).map(|i| if any[i] { layer.state(Some(&block.cell(i))) } else { zero }).collect()
}

/// The cells of block `key` that each `(layer, drawing)` draws, in cell order,
/// each layer's cell states read once for all of them. Probability and field
/// layers (and their variance) are drawn only where the map's first layer of
/// classes, if any, is OCCUPIED, as the original draws traversability on the
/// semantic surface.
pub fn block_cells(map: &Map, key: BlockKey, drawings: &[(&dyn Layer, &Drawing)]) -> Vec<Vec<DrawnCell>> {
    let geo = map.geometry();
    let cells = geo.cells_per_block();
    let block_of = |layer: &dyn Layer| map.layer(layer.name()).and_then(|(_, g)| g.block(key));
    let surface = map.layers().find(|(l, _)| l.cell_kind().is_categorical()).map(|(l, _)| l);
    let mut states: Vec<(&str, Vec<CellState>)> = Vec::new();
    let mut states_of = |layer: &dyn Layer| -> Vec<CellState> {
        if let Some((_, s)) = states.iter().find(|(n, _)| *n == layer.name()) {
            return s.clone();
        }
        let s = block_states(layer, block_of(layer), cells);
        states.push((map.layer(layer.name()).expect("a map layer").0.name(), s.clone()));
        s
    };
    let b = key.coord();
    drawings
        .iter()
        .map(|&(layer, drawing)| {
            let Some(block) = block_of(layer) else { return Vec::new() };
            let categorical = layer.cell_kind().is_categorical();
            let on_surface = !categorical && !matches!(drawing, Drawing::Occupied | Drawing::Free);
            let (own, gate) = match (on_surface, surface) {
                (true, Some(s)) => (None, Some(states_of(s))),
                _ => (Some(states_of(layer)), None),
            };
            let mut out = Vec::new();
            for i in 0..cells {
                let wanted = match (&own, &gate) {
                    (Some(own), _) => match drawing {
                        Drawing::Semantic(_) | Drawing::Occupied => own[i] == CellState::Occupied,
                        Drawing::Free => own[i] == CellState::Free,
                        Drawing::Variance if categorical => own[i] == CellState::Occupied,
                        _ => own[i] != CellState::Unknown,
                    },
                    (None, Some(gate)) => gate[i] == CellState::Occupied,
                    (None, None) => unreachable!("either the layer's own states or the surface's"),
                };
                if !wanted {
                    continue;
                }
                let stats = block.cell(i);
                if own.is_none() && layer.state(Some(&stats)) == CellState::Unknown {
                    continue;
                }
                let centre = geo.cell_center(geo.cell_in_block(b, i));
                let value = match drawing {
                    Drawing::Semantic(_) => match layer.posterior(&stats) {
                        Posterior::Categorical { evidence, prior } => categorical_argmax(evidence, prior) as f32,
                        _ => 0.0,
                    },
                    Drawing::Binary | Drawing::Field => layer.value(Some(&stats)).p.unwrap_or(0.0),
                    Drawing::Variance => layer.value(Some(&stats)).variance.unwrap_or(0.0),
                    Drawing::Occupied => centre[2] as f32,
                    Drawing::Free => 0.0,
                };
                out.push((centre, value));
            }
            out
        })
        .collect()
}

/// The extent of `values` on a drawing's scale, `None` when empty.
pub fn extent(kind: ScaleKind, values: impl Iterator<Item = f32>) -> Option<(f64, f64)> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v as f64), b.max(v as f64)));
    match kind {
        _ if lo > hi => None,
        ScaleKind::None => Some((0.0, 1.0)),
        ScaleKind::FromZero => Some((0.0, hi)),
        ScaleKind::Range => Some((lo, hi)),
    }
}

/// All cubes of one drawing of `layer`, coloured over the extent of their
/// values (`z_range` fixes the height scale of occupancy when `min_z < max_z`).
pub fn draw(drawing: &Drawing, map: &Map, layer: &dyn Layer, z_range: (f64, f64)) -> Cubes {
    let (_, grid) = map.layer(layer.name()).expect("layer of this map");
    let cells: Vec<DrawnCell> =
        grid.sorted_keys().into_iter().flat_map(|key| block_cells(map, key, &[(layer, drawing)]).remove(0)).collect();
    let scale = match drawing {
        Drawing::Occupied if z_range.0 < z_range.1 => z_range,
        _ => extent(drawing.scale_kind(), cells.iter().map(|c| c.1)).unwrap_or((0.0, 1.0)),
    };
    cells.into_iter().map(|(p, v)| (p, drawing.colour(v, scale))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hue_wheel() {
        assert_eq!(hue(0.0), [1.0, 0.0, 0.0, 1.0]);
        assert_eq!(hue(1.0 / 3.0)[1], 1.0);
        assert_eq!(hue(2.0 / 3.0)[2], 1.0);
    }

    #[test]
    fn colours_by_scale() {
        assert_eq!(Drawing::Binary.colour(0.7, (0.0, 1.0)), [0.0, 1.0, 0.0, 1.0]);
        assert_eq!(Drawing::Binary.colour(0.5, (0.0, 1.0)), [1.0, 0.0, 0.0, 1.0]);
        // Jet: the bottom of the scale is blue, the top red.
        assert!(Drawing::Variance.colour(0.0, (0.0, 2.0))[2] > 0.4);
        assert!(Drawing::Variance.colour(2.0, (0.0, 2.0))[0] > 0.4);
        assert_eq!(extent(ScaleKind::FromZero, [0.5, 0.25].into_iter()), Some((0.0, 0.5)));
        assert_eq!(extent(ScaleKind::Range, [0.5, 0.25].into_iter()), Some((0.25, 0.5)));
        assert_eq!(extent(ScaleKind::Range, std::iter::empty()), None);
    }
}
