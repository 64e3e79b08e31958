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

/// Posterior statistics of one layer over its known (not UNKNOWN) cells.
#[derive(Clone, Debug, Serialize)]
pub struct LayerStatistics {
    pub name: String,
    pub kind: String,
    pub known_cells: u64,
    /// What `mean_p` averages: p(argmax class), P(occupied), P(traversable) or the field's mean.
    pub p_is: String,
    pub mean_p: f64,
    pub p_range: [f32; 2],
    pub mean_variance: f64,
    pub variance_range: [f32; 2],
}

/// Per-layer posterior statistics, in layer order (`mlmap info`).
pub fn layer_statistics(map: &Map) -> Vec<LayerStatistics> {
    use rayon::prelude::*;
    map.layers()
        .map(|(l, g)| {
            let blocks: Vec<_> = g.iter().collect();
            let acc = blocks
                .par_iter()
                .map(|(_, data)| {
                    let mut a = Accumulator::default();
                    for cell in data.cells() {
                        let v = l.value(Some(&cell));
                        if v.state.is_known() {
                            a.add(v.p, v.variance);
                        }
                    }
                    a
                })
                .reduce(Accumulator::default, Accumulator::merge);
            let p_is = match l.cell_kind() {
                CellKind::Categorical { .. } => "p(most probable class)".to_string(),
                CellKind::Occupancy => "P(occupied)".to_string(),
                CellKind::Probability { of } => format!("P({of})"),
                CellKind::ScalarField { field } => format!("{field} mean"),
            };
            LayerStatistics {
                name: l.name().to_string(),
                kind: l.kind().to_string(),
                known_cells: acc.n,
                p_is,
                mean_p: acc.p_sum / acc.n.max(1) as f64,
                p_range: acc.p_range,
                mean_variance: acc.var_sum / acc.n.max(1) as f64,
                variance_range: acc.var_range,
            }
        })
        .collect()
}

/// Sums and ranges of the known cells' means and variances.
#[derive(Clone, Copy, Debug)]
struct Accumulator {
    n: u64,
    p_sum: f64,
    var_sum: f64,
    p_range: [f32; 2],
    var_range: [f32; 2],
}

impl Default for Accumulator {
    fn default() -> Self {
        let empty = [f32::INFINITY, f32::NEG_INFINITY];
        Accumulator { n: 0, p_sum: 0.0, var_sum: 0.0, p_range: empty, var_range: empty }
    }
}

impl Accumulator {
    fn add(&mut self, p: Option<f32>, variance: Option<f32>) {
        let (p, var) = (p.unwrap_or(f32::NAN), variance.unwrap_or(f32::NAN));
        if !(p.is_finite() && var.is_finite()) {
            return;
        }
        self.n += 1;
        self.p_sum += p as f64;
        self.var_sum += var as f64;
        self.p_range = [self.p_range[0].min(p), self.p_range[1].max(p)];
        self.var_range = [self.var_range[0].min(var), self.var_range[1].max(var)];
    }

    fn merge(self, o: Accumulator) -> Accumulator {
        Accumulator {
            n: self.n + o.n,
            p_sum: self.p_sum + o.p_sum,
            var_sum: self.var_sum + o.var_sum,
            p_range: [self.p_range[0].min(o.p_range[0]), self.p_range[1].max(o.p_range[1])],
            var_range: [self.var_range[0].min(o.var_range[0]), self.var_range[1].max(o.var_range[1])],
        }
    }
}

/// The statistics as a table, one line per layer.
pub fn statistics_table(stats: &[LayerStatistics]) -> String {
    let mut t = String::from(
        "layer                    known cells  mean (range)                       variance mean (range)\n",
    );
    for s in stats {
        if s.known_cells == 0 {
            t.push_str(&format!("{:<24} {:>11}  -\n", s.name, 0));
            continue;
        }
        t.push_str(&format!(
            "{:<24} {:>11}  {} {:.4} ({:.4} .. {:.4})  {:.3e} ({:.2e} .. {:.2e})\n",
            s.name,
            s.known_cells,
            s.p_is,
            s.mean_p,
            s.p_range[0],
            s.p_range[1],
            s.mean_variance,
            s.variance_range[0],
            s.variance_range[1]
        ));
    }
    t
}
