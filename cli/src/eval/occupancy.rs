//! Occupancy against a ground truth (`mlmap eval occupancy`).
//!
//! The truth cells are the known voxels of an OctoMap truth file at its finest
//! resolution (see [`mlmap_io::import::TruthMap`]), or, for a synthetic
//! dataset file, the world's exact truth on the evaluated map's lattice
//! (observable cells only, [`super::synthetic_truth`]). For each, the evaluated map
//! makes a call at the cell centre: OCCUPIED, FREE or UNKNOWN (an mlmap map:
//! its occupancy or semantic layer's state; an OctoMap tree: `search` → none is
//! unknown, else occupied when the occupancy exceeds the tree's
//! `occupancy_thres`). For class X ∈ {occupied, free}: TP = truth X and call X,
//! FP = truth not-X and call X, FN = truth X and call not X (including unknown).
//! Precision = TP/(TP+FP), recall = TP/(TP+FN), F1 their harmonic mean,
//! IoU = TP/(TP+FP+FN); the unknown share is the fraction of truth cells called
//! UNKNOWN. Cells a map knows outside the truth are not scored.
//!
//! A synthetic world with moving objects adds `ghost`: of the swept truth cells
//! (FREE at the end of the run, filled by a moving object at some frame and
//! crossed by a line of sight after it, see [`super::synthetic_truth`]), how
//! many the map calls OCCUPIED: what it kept of objects that moved away.

use anyhow::{anyhow, Context, Result};
use mlmap_core::{CellKind, CellState, Map};
use octomap_bridge::{Tree, TreeKind};
use serde::Serialize;

use mlmap_io::import::TruthMap;

/// Scores of one class.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ClassMetrics {
    pub precision: f64,
    pub recall: f64,
    pub f1: f64,
    pub iou: f64,
    pub tp: u64,
    pub fp: u64,
    #[serde(rename = "fn")]
    pub fn_: u64,
}

impl ClassMetrics {
    fn from_counts(tp: u64, fp: u64, fn_: u64) -> Self {
        let ratio = |a: u64, b: u64| if b == 0 { 0.0 } else { a as f64 / b as f64 };
        let precision = ratio(tp, tp + fp);
        let recall = ratio(tp, tp + fn_);
        let f1 = if precision + recall > 0.0 { 2.0 * precision * recall / (precision + recall) } else { 0.0 };
        ClassMetrics { precision, recall, f1, iou: ratio(tp, tp + fp + fn_), tp, fp, fn_ }
    }
}

/// The result of `mlmap eval occupancy`.
#[derive(Clone, Debug, Serialize)]
pub struct OccupancyEvaluation {
    pub truth_cells: u64,
    pub truth_occupied: u64,
    pub truth_free: u64,
    pub occupied: ClassMetrics,
    pub free: ClassMetrics,
    /// Share of truth cells the map calls UNKNOWN.
    pub unknown_share: f64,
    pub unknown_share_occupied: f64,
    pub unknown_share_free: f64,
    /// Only against a synthetic world with moving objects.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ghost: Option<GhostCount>,
}

/// What a map kept of moving objects that left.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct GhostCount {
    /// Swept cells the map calls OCCUPIED.
    pub cells: u64,
    /// Swept cells: FREE at the end, filled by a moving object earlier and seen after it left.
    pub swept_cells: u64,
}

/// Counts the swept cells that `call` (at the cell centre) reads OCCUPIED.
pub fn count_ghosts(swept: &[[i32; 3]], truth: &TruthMap, call: impl Fn([f64; 3]) -> CellState) -> GhostCount {
    let cells = swept.iter().filter(|&&c| call(truth.center(c)) == CellState::Occupied).count() as u64;
    GhostCount { cells, swept_cells: swept.len() as u64 }
}

/// Scores the calls `call(cell centre)` against the truth.
pub fn eval_occupancy(truth: &TruthMap, call: impl Fn([f64; 3]) -> CellState) -> OccupancyEvaluation {
    // counts[truth occupied][call: 0 unknown, 1 free, 2 occupied]
    let mut counts = [[0u64; 3]; 2];
    for &(c, occ) in &truth.cells {
        let k = match call(truth.center(c)) {
            CellState::Occupied => 2,
            CellState::Free => 1,
            _ => 0,
        };
        counts[occ as usize][k] += 1;
    }
    let (free_row, occ_row) = (counts[0], counts[1]);
    let n_occ: u64 = occ_row.iter().sum();
    let n_free: u64 = free_row.iter().sum();
    let share = |a: u64, b: u64| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    OccupancyEvaluation {
        truth_cells: n_occ + n_free,
        truth_occupied: n_occ,
        truth_free: n_free,
        occupied: ClassMetrics::from_counts(occ_row[2], free_row[2], n_occ - occ_row[2]),
        free: ClassMetrics::from_counts(free_row[1], occ_row[1], n_free - free_row[1]),
        unknown_share: share(occ_row[0] + free_row[0], n_occ + n_free),
        unknown_share_occupied: share(occ_row[0], n_occ),
        unknown_share_free: share(free_row[0], n_free),
        ghost: None,
    }
}

/// Scores an mlmap map's `layer` (default: the first occupancy layer, else the first semantic layer).
pub fn eval_occupancy_map(truth: &TruthMap, map: &Map, layer: Option<&str>) -> Result<(String, OccupancyEvaluation)> {
    let (name, call) = map_calls(map, layer)?;
    Ok((name, eval_occupancy(truth, call)))
}

/// The layer's name and its call at a point.
fn map_calls<'m>(map: &'m Map, layer: Option<&str>) -> Result<(String, impl Fn([f64; 3]) -> CellState + 'm)> {
    let (l, g) = match layer {
        Some(n) => map.layer(n).ok_or_else(|| anyhow!("the map has no layer `{n}`"))?,
        None => map
            .layers()
            .find(|(l, _)| l.cell_kind() == CellKind::Occupancy)
            .or_else(|| map.layers().find(|(l, _)| l.cell_kind().is_categorical()))
            .ok_or_else(|| anyhow!("the map has no occupancy or semantic layer"))?,
    };
    if !l.cell_kind().has_occupancy() {
        return Err(anyhow!("layer `{}` ({}) has no free/occupied state", l.name(), l.kind()));
    }
    let geo = map.geometry();
    let call = move |p: [f64; 3]| match geo.cell_of(p) {
        Ok(cell) => {
            let (block, local) = geo.locate(cell);
            l.state(g.cell(block.key(), local).as_deref())
        }
        Err(_) => CellState::Unknown,
    };
    Ok((l.name().to_string(), call))
}

/// Scores an OctoMap tree.
pub fn eval_occupancy_octree<K: TreeKind>(truth: &TruthMap, tree: &Tree<K>) -> OccupancyEvaluation {
    eval_occupancy(truth, tree_calls(tree))
}

/// The tree's call at a point.
fn tree_calls<K: TreeKind>(tree: &Tree<K>) -> impl Fn([f64; 3]) -> CellState + '_ {
    let thres = tree.occupancy_thres();
    move |p| match tree.search(p[0], p[1], p[2]) {
        None => CellState::Unknown,
        Some(o) if o > thres => CellState::Occupied,
        Some(_) => CellState::Free,
    }
}

/// The truth on the evaluated lattice, with the swept cells where something moved.
struct Truth {
    map: TruthMap,
    swept: Option<Vec<[i32; 3]>>,
}

/// Scores the calls and counts ghosts where the truth has swept cells.
fn score(truth: &Truth, call: impl Fn([f64; 3]) -> CellState) -> OccupancyEvaluation {
    let mut e = eval_occupancy(&truth.map, &call);
    e.ghost = truth.swept.as_ref().map(|swept| count_ghosts(swept, &truth.map, &call));
    e
}

/// The truth on `tree`'s lattice and the tree's scores against it.
fn score_tree<K: TreeKind>(
    tree: &Tree<K>,
    truth_at: impl Fn(f64) -> Result<Truth>,
) -> Result<(Truth, OccupancyEvaluation)> {
    let truth = truth_at(tree.resolution())?;
    let e = score(&truth, tree_calls(tree));
    Ok((truth, e))
}

/// `mlmap eval occupancy`: the JSON result and a table for people.
pub fn run_occupancy_cli(
    truth_path: &std::path::Path,
    map: Option<&std::path::Path>,
    octomap: Option<&std::path::Path>,
    layer: Option<&str>,
) -> Result<(serde_json::Value, String)> {
    // A dataset file names a synthetic world: its exact truth on the evaluated lattice.
    let is_world = truth_path.extension().is_some_and(|e| e == "yaml" || e == "yml");
    let truth_at = |resolution: f64| -> Result<Truth> {
        if !is_world {
            return Ok(Truth { map: TruthMap::read(truth_path)?, swept: None });
        }
        let cfg = mlmap::config::load(None, Some(truth_path), &[])?;
        if mlmap::dataset::format(&cfg)? != "synthetic" {
            anyhow::bail!(
                "--truth {}: exact truth needs `format: synthetic` (or give a .bt/.ot)",
                truth_path.display()
            );
        }
        let world = mlmap::dataset::synthetic_world(&cfg)?;
        let bar = crate::progress::bar(world.len() as u64, "truth");
        let truth = super::synthetic_truth::synthetic_truth(&world, resolution, || bar.inc(1));
        bar.finish_and_clear();
        Ok(Truth { map: truth.map, swept: truth.swept })
    };
    let (truth, e, source_key, source, layer_name) = match (map, octomap) {
        (Some(m), None) => {
            let map = mlmap::setup::load_map(m)?;
            let truth = truth_at(map.geometry().resolution())?;
            let (name, call) = map_calls(&map, layer)?;
            let e = score(&truth, call);
            (truth, e, "map", m, Some(name))
        }
        (None, Some(o)) => {
            let tree = octomap_bridge::AnyTree::read(o).with_context(|| format!("cannot read {}", o.display()))?;
            let (truth, e) = match &tree {
                octomap_bridge::AnyTree::OcTree(t) => score_tree(t, truth_at)?,
                octomap_bridge::AnyTree::ColorOcTree(t) => score_tree(t, truth_at)?,
            };
            (truth, e, "octomap", o, None)
        }
        _ => anyhow::bail!("give exactly one of --map and --octomap"),
    };
    let mut v = serde_json::to_value(&e)?;
    v[source_key] = serde_json::json!(source.display().to_string());
    if let Some(n) = &layer_name {
        v["layer"] = serde_json::json!(n);
    }
    v["truth"] = serde_json::json!(truth_path.display().to_string());
    v["truth_resolution"] = serde_json::json!(truth.map.resolution);
    let what = match &layer_name {
        Some(n) => format!("{} (layer {n})", source.display()),
        None => format!("{} (OctoMap)", source.display()),
    };
    let mut human = format!(
        "{what} vs {}: {} truth cells ({} occupied)\n           precision  recall     F1    IoU\noccupied   {:9.4} {:7.4} {:6.4} {:6.4}\nfree       {:9.4} {:7.4} {:6.4} {:6.4}\nunknown share {:.4} (occupied {:.4}, free {:.4})\n",
        truth_path.display(),
        e.truth_cells,
        e.truth_occupied,
        e.occupied.precision,
        e.occupied.recall,
        e.occupied.f1,
        e.occupied.iou,
        e.free.precision,
        e.free.recall,
        e.free.f1,
        e.free.iou,
        e.unknown_share,
        e.unknown_share_occupied,
        e.unknown_share_free
    );
    if let Some(g) = e.ghost {
        let share = if g.swept_cells == 0 { 0.0 } else { g.cells as f64 / g.swept_cells as f64 };
        human += &format!(
            "ghost cells {} of {} swept by moving objects ({share:.4}): OCCUPIED where an object has left\n",
            g.cells, g.swept_cells
        );
    }
    Ok((v, human))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_unknown_as_a_miss_but_not_a_false_alarm() {
        let truth = TruthMap {
            resolution: 1.0,
            cells: vec![([0, 0, 0], true), ([1, 0, 0], true), ([2, 0, 0], false), ([3, 0, 0], false)],
        };
        let e = eval_occupancy(&truth, |p| match p[0] as i32 {
            0 => CellState::Occupied,
            1 => CellState::Unknown,
            2 => CellState::Occupied,
            _ => CellState::Free,
        });
        assert_eq!((e.occupied.tp, e.occupied.fp, e.occupied.fn_), (1, 1, 1));
        assert!((e.occupied.f1 - 0.5).abs() < 1e-12);
        assert!((e.free.precision - 1.0).abs() < 1e-12 && (e.free.recall - 0.5).abs() < 1e-12);
        assert!((e.unknown_share - 0.25).abs() < 1e-12);
        assert!((e.unknown_share_occupied - 0.5).abs() < 1e-12);
        assert_eq!(e.ghost, None);
        assert!(serde_json::to_value(&e).unwrap().get("ghost").is_none(), "no ghost object without moving objects");
    }

    #[test]
    fn ghosts_are_the_swept_cells_called_occupied() {
        let truth =
            TruthMap { resolution: 1.0, cells: vec![([0, 0, 0], false), ([1, 0, 0], false), ([2, 0, 0], false)] };
        let swept = [[0, 0, 0], [1, 0, 0]];
        let g = count_ghosts(&swept, &truth, |p| if p[0] < 1.0 { CellState::Occupied } else { CellState::Free });
        assert_eq!(g, GhostCount { cells: 1, swept_cells: 2 });
    }
}
