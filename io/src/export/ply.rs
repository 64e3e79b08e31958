//! Binary little-endian PLY of cell centres with per-layer fields, readable
//! by Open3D, CloudCompare, PCL and ply-rs.
//!
//! One vertex per cell known in any exported layer, in cell-index order:
//! `x y z` (float, the cell centre), `red green blue` (uchar; the first
//! semantic layer's class colour, when its palette resolves), then per layer
//! `L` (its name with characters other than letters, digits and `_` replaced by `_`):
//! by what its cells hold ([`CellKind`]):
//! - categorical (semantic): `L_class` (int, −1 where unknown), `L_prob` (the largest class probability), `L_var`;
//! - occupancy: `L_state` (uchar: 0 unknown, 1 free, 2 occupied), `L_p` (P(occupied)), `L_var`;
//! - probability (traversability): `L_p` (P(traversable)), `L_var`;
//! - scalar field (gaussian): `L_mean`, `L_var`.
//!
//! Float fields are NaN where the layer does not know the cell.

use std::io::Write;
use std::path::Path;

use anyhow::{anyhow, Result};
use mlmap_core::{CellIndex, CellKind, CellState, CellValue, Layer, LayerGrid, Map};

use super::palette::{resolve_palette, Palette};
use super::{known_in_any, pick_layer};

#[derive(Clone, Copy)]
enum Prop {
    Float,
    Int,
    UChar,
}

impl Prop {
    fn name(self) -> &'static str {
        match self {
            Prop::Float => "float",
            Prop::Int => "int",
            Prop::UChar => "uchar",
        }
    }
}

fn sanitise(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect()
}

/// The properties of one layer: (suffix, type).
fn layer_props(kind: &CellKind) -> &'static [(&'static str, Prop)] {
    match kind {
        CellKind::Categorical { .. } => &[("class", Prop::Int), ("prob", Prop::Float), ("var", Prop::Float)],
        CellKind::Occupancy => &[("state", Prop::UChar), ("p", Prop::Float), ("var", Prop::Float)],
        CellKind::Probability { .. } => &[("p", Prop::Float), ("var", Prop::Float)],
        CellKind::ScalarField { .. } => &[("mean", Prop::Float), ("var", Prop::Float)],
    }
}

fn write_layer_values(w: &mut dyn Write, kind: &CellKind, v: Option<&CellValue>) -> std::io::Result<()> {
    let known = v.filter(|v| v.state.is_known());
    let f = |x: Option<f32>| x.unwrap_or(f32::NAN).to_le_bytes();
    let p = known.and_then(|v| v.p);
    let var = known.and_then(|v| v.variance);
    match kind {
        CellKind::Categorical { .. } => {
            let class = known.and_then(|v| v.class).map_or(-1i32, |c| c as i32);
            w.write_all(&class.to_le_bytes())?;
            w.write_all(&f(p))?;
            w.write_all(&f(var))
        }
        CellKind::Occupancy => {
            let state = match known.map(|v| v.state) {
                Some(CellState::Free) => 1u8,
                Some(CellState::Occupied) => 2,
                _ => 0,
            };
            w.write_all(&[state])?;
            w.write_all(&f(p))?;
            w.write_all(&f(var))
        }
        CellKind::Probability { .. } | CellKind::ScalarField { .. } => {
            w.write_all(&f(p))?;
            w.write_all(&f(var))
        }
    }
}

/// Writes the PLY; returns the number of points and the palette used for colours.
pub fn write_ply(map: &Map, layer: Option<&str>, labels: Option<&str>, out: &Path) -> Result<(usize, Option<String>)> {
    let layers: Vec<(&dyn Layer, &LayerGrid)> = match layer {
        Some(n) => vec![pick_layer(map, Some(n), &[])?],
        None => map.layers().collect(),
    };
    if layers.is_empty() {
        return Err(anyhow!("the map has no layers"));
    }
    let semantic = layers.iter().position(|(l, _)| l.cell_kind().is_categorical());
    let palette: Option<Palette> = match (semantic, labels) {
        (Some(i), Some(_)) => Some(resolve_palette(layers[i].0, labels)?),
        (Some(i), None) => resolve_palette(layers[i].0, None).ok(),
        (None, _) => None,
    };
    let kinds: Vec<CellKind> = layers.iter().map(|(l, _)| l.cell_kind()).collect();
    let cells = known_in_any(map, &layers);
    let geo = map.geometry();

    let mut header = String::from("ply\nformat binary_little_endian 1.0\ncomment written by mlmap: cell centres\n");
    header.push_str(&format!("comment resolution {}\n", geo.resolution()));
    for (l, _) in &layers {
        header.push_str(&format!("comment layer {} {}\n", sanitise(l.name()), l.kind()));
    }
    if let Some(p) = &palette {
        header.push_str(&format!("comment colours: label set {}\n", p.name));
    }
    header.push_str(&format!("element vertex {}\n", cells.len()));
    header.push_str("property float x\nproperty float y\nproperty float z\n");
    if palette.is_some() {
        header.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    for (l, _) in &layers {
        for (suffix, ty) in layer_props(&l.cell_kind()) {
            header.push_str(&format!("property {} {}_{suffix}\n", ty.name(), sanitise(l.name())));
        }
    }
    header.push_str("end_header\n");
    mlmap_core::atomic::write_atomic(out, |w| {
        w.write_all(header.as_bytes())?;
        write_vertices(w, map, &layers, &cells, palette.as_ref().zip(semantic), &kinds)
    })?;
    Ok((cells.len(), palette.map(|p| p.name)))
}

/// One binary vertex per cell: centre, class colour if any, each layer's properties.
fn write_vertices(
    w: &mut dyn Write,
    map: &Map,
    layers: &[(&dyn Layer, &LayerGrid)],
    cells: &[CellIndex],
    colours: Option<(&Palette, usize)>,
    kinds: &[CellKind],
) -> std::io::Result<()> {
    let geo = map.geometry();
    for cell in cells {
        let (block, local) = geo.locate(*cell);
        let values: Vec<Option<CellValue>> = layers
            .iter()
            .map(|(l, g)| {
                let stats = g.cell(block.key(), local);
                let stats = stats.as_deref();
                (l.state(stats) != CellState::Unknown).then(|| l.value(stats))
            })
            .collect();
        let c = geo.cell_center(*cell);
        for v in c {
            w.write_all(&(v as f32).to_le_bytes())?;
        }
        if let Some((p, i)) = colours {
            let rgb = values[i].as_ref().and_then(|v| v.class).map_or([0, 0, 0], |k| p.color(k));
            w.write_all(&rgb)?;
        }
        for (kind, v) in kinds.iter().zip(&values) {
            write_layer_values(w, kind, v.as_ref())?;
        }
    }
    Ok(())
}
