//! The JSON summary of a map that `run` and `info` print.

use std::collections::BTreeMap;

use mlmap_core::{CellKind, Map, MapSummary};
use serde::Serialize;

/// Cell states of the primary layer (the first semantic layer, else the first occupancy layer).
#[derive(Clone, Debug, Default, Serialize)]
pub struct States {
    pub occupied: usize,
    pub free: usize,
    pub unknown: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct RunSummary {
    pub scans: u64,
    pub blocks: usize,
    pub cells: usize,
    pub primary_layer: String,
    pub states: States,
    /// Most probable class → OCCUPIED cells, primary layer.
    pub classes: BTreeMap<u32, usize>,
    pub memory_bytes: usize,
    pub bytes_per_cell: f64,
    pub layers: Vec<mlmap_core::LayerSummary>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map: Option<String>,
}

pub fn summarize(map: &Map, path: Option<&std::path::Path>) -> RunSummary {
    let s: MapSummary = map.summary();
    // The layer whose states the run reports: classes first, then occupancy.
    let by_cells =
        |test: fn(&CellKind) -> bool| map.layers().find(|(l, _)| test(&l.cell_kind())).map(|(l, _)| l.name());
    let name = by_cells(CellKind::is_categorical).or_else(|| by_cells(CellKind::has_occupancy));
    let primary =
        s.layers.iter().find(|l| Some(l.name.as_str()) == name).or(s.layers.first()).cloned().unwrap_or_default();
    let get = |k: &str| primary.states.get(k).copied().unwrap_or(0);
    RunSummary {
        scans: s.scans,
        blocks: s.blocks,
        cells: s.cells,
        primary_layer: primary.name.clone(),
        states: States { occupied: get("occupied"), free: get("free"), unknown: get("unknown") },
        classes: primary.classes.clone(),
        memory_bytes: s.memory_bytes,
        bytes_per_cell: s.bytes_per_cell,
        layers: s.layers,
        map: path.map(|p| p.display().to_string()),
    }
}

impl RunSummary {
    /// A short human-readable table.
    pub fn table(&self) -> String {
        let mut t = format!(
            "scans {}  blocks {}  cells {}  ({:.1} bytes/cell)\n{}: occupied {}  free {}  unknown {}\n",
            self.scans,
            self.blocks,
            self.cells,
            self.bytes_per_cell,
            self.primary_layer,
            self.states.occupied,
            self.states.free,
            self.states.unknown
        );
        if !self.classes.is_empty() {
            t.push_str("class  occupied cells\n");
            for (c, n) in &self.classes {
                t.push_str(&format!("{c:>5}  {n}\n"));
            }
        }
        t
    }
}
