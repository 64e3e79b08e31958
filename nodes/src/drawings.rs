//! Which marker topics a map's layers get and what each draws, by what the
//! layer's cells hold ([`CellKind`]), so a new layer kind is drawn without
//! changes here. The first layer's main topic keeps the original's name (the
//! configuration's `topic`, else the original default); the others are
//! `/<layer>_map`, with variance maps on `~<layer>_variance_map`.

use mlmap::config::RawConfig;
use mlmap_core::{CellKind, Layer, Map};
use mlmap_io::export::{resolve_palette, Palette};
use mlmap_io::render::jet;

use crate::markers::{binary_cubes, field_cubes, occupancy_cubes, semantic_cubes, variance_cubes, Cubes};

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
    Palette { name: "jet".into(), colors }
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

/// The cubes of one drawing of `layer`. `variance_max` is the largest
/// variance drawn so far for this layer (raised here); `z_range` is the
/// occupancy colour scale (`min_z`, `max_z`; equal: the map's extent).
pub fn draw(drawing: &Drawing, map: &Map, layer: &dyn Layer, variance_max: &mut f32, z_range: (f64, f64)) -> Cubes {
    match drawing {
        Drawing::Semantic(palette) => semantic_cubes(map, layer, palette),
        Drawing::Binary => binary_cubes(map, layer),
        Drawing::Field => field_cubes(map, layer),
        Drawing::Variance => variance_cubes(map, layer, variance_max),
        Drawing::Occupied => occupancy_cubes(map, layer, z_range.0, z_range.1).0,
        Drawing::Free => occupancy_cubes(map, layer, z_range.0, z_range.1).1,
    }
}
