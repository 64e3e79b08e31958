//! The plugin seam: what a map layer must provide, and what layers exchange.
//!
//! A layer owns no storage. While it takes in a scan it gets read-only
//! [`LayerView`]s of the layers it declared in [`Layer::reads`] and says what
//! to fold into its grid ([`Folds`]); the map runs the folds.
//! Layers talk to each other only through [`Posterior`], never by type.

use crate::compat::Compat;
use crate::error::Result;
use crate::geometry::BlockKey;
use crate::geometry::Geometry;
use crate::grid::{BlockStats, CellStats, LayerGrid};
use crate::integrate::Folds;
use crate::prepare::{PrepareParams, PreparedScan};

/// Occupancy-style state of a cell. Layers without an occupancy notion
/// report `Observed` for cells with evidence.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum CellState {
    Unknown,
    Free,
    Occupied,
    Observed,
}

impl CellState {
    pub fn is_known(self) -> bool {
        self != CellState::Unknown
    }

    /// The lowercase name used in JSON.
    pub fn name(self) -> &'static str {
        match self {
            CellState::Unknown => "unknown",
            CellState::Free => "free",
            CellState::Occupied => "occupied",
            CellState::Observed => "observed",
        }
    }
}

/// Whether a cell's evidence says anything: some channel's evidence moves
/// its f32 posterior parameter off the prior (`prior + e > prior`). Evidence
/// below half a unit in the last place of the prior (about 6e-11 at prior
/// 0.001) leaves the posterior equal to the prior, so in `exact` mode such a
/// cell is UNKNOWN, not a tie that reads as class 0.
pub fn carries_evidence(evidence: &[f32], prior: f32) -> bool {
    evidence.iter().any(|&e| e + prior > prior)
}

/// The most probable class of a Dirichlet (`prior + evidence`), ties to the first class.
pub fn categorical_argmax(evidence: &[f32], prior: f32) -> usize {
    let mut best = 0;
    for (c, &e) in evidence.iter().enumerate() {
        if e + prior > evidence[best] + prior {
            best = c;
        }
    }
    best
}

/// A cell's posterior in a layer-independent form.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Posterior<'a> {
    /// Dirichlet: concentration of class `c` is `prior + evidence[c]`.
    Categorical { evidence: &'a [f32], prior: f32 },
    /// Beta(a, b).
    Beta { a: f32, b: f32 },
    /// Normal mean with its variance.
    Gaussian { mean: f32, variance: f32 },
}

/// What a layer's cells hold, so that exports, evaluation and drawings treat a
/// layer by its cells, never by its kind name: a new kind that says what its
/// cells are is exported, scored and drawn without changes elsewhere.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(tag = "cells", rename_all = "snake_case")]
pub enum CellKind {
    /// A distribution over `classes` classes, class 0 = free: the most probable
    /// class, class probabilities, and FREE / OCCUPIED by that class.
    Categorical { classes: usize },
    /// P(occupied): FREE / OCCUPIED / UNKNOWN by the layer's thresholds.
    Occupancy,
    /// The probability that a cell has the property `of` (`traversable`).
    Probability { of: String },
    /// A real-valued field (`friction`) with a mean and a variance.
    ScalarField { field: String },
}

impl CellKind {
    /// Cells are FREE or OCCUPIED: the layer can stand for occupancy (OctoMap
    /// trees, occupancy scores) and marks the surface other drawings sit on.
    pub fn has_occupancy(&self) -> bool {
        matches!(self, CellKind::Categorical { .. } | CellKind::Occupancy)
    }

    /// Cells have a most probable class.
    pub fn is_categorical(&self) -> bool {
        matches!(self, CellKind::Categorical { .. })
    }
}

/// What a query returns for one layer.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CellValue {
    pub state: CellState,
    /// Most probable class (categorical layers).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub class: Option<u32>,
    /// Class probabilities (categorical layers).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub probabilities: Option<Vec<f32>>,
    /// Posterior mean: P(occupied), P(traversable), the field mean, or p(class).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p: Option<f32>,
    /// Posterior variance (of the argmax class for categorical layers).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub variance: Option<f32>,
}

impl CellValue {
    pub fn unknown() -> Self {
        CellValue { state: CellState::Unknown, class: None, probabilities: None, p: None, variance: None }
    }
}

/// Read access to another layer's posterior.
pub struct LayerView<'a> {
    pub layer: &'a dyn Layer,
    pub grid: &'a LayerGrid,
    pub geometry: &'a Geometry,
}

impl<'a> LayerView<'a> {
    /// Statistics of the cell containing `p`, if its block is allocated.
    pub fn stats_at(&self, p: [f32; 3]) -> Option<CellStats> {
        self.reader().stats_at(p)
    }

    /// A reader for a run of nearby points (a scan's voxel order), which looks
    /// a block up once for all its points in a row.
    pub fn reader(&self) -> NearbyReader<'_, 'a> {
        NearbyReader { view: self, last: None }
    }
}

/// [`LayerView::stats_at`] with the last block remembered.
pub struct NearbyReader<'v, 'a> {
    view: &'v LayerView<'a>,
    last: Option<(BlockKey, Option<BlockStats<'a>>)>,
}

impl NearbyReader<'_, '_> {
    /// Statistics of the cell containing `p`, if its block is allocated.
    pub fn stats_at(&mut self, p: [f32; 3]) -> Option<CellStats> {
        let cell = self.view.geometry.cell_of_f32(p).ok()?;
        let (block, local) = self.view.geometry.locate(cell);
        let key = block.key();
        let block = match self.last {
            Some((k, b)) if k == key => b,
            _ => {
                let b = self.view.grid.block(key);
                self.last = Some((key, b));
                b
            }
        };
        block.map(|b| b.cell(local))
    }
}

/// Everything a layer may use while folding one scan.
pub struct UpdateContext<'a> {
    pub scan: &'a PreparedScan,
    pub geometry: &'a Geometry,
    pub compat: Compat,
    pub prepare: &'a PrepareParams,
    pub seed: u64,
    /// Views of the layers named by [`Layer::reads`], in that order, already
    /// updated with this scan.
    pub inputs: Vec<LayerView<'a>>,
    /// Per input, whether it took this scan (see [`Layer::skips`]); an input
    /// that did not holds no evidence of this scan to read.
    pub fresh: Vec<bool>,
}

/// A map layer plugin.
pub trait Layer: Send + Sync {
    /// Instance name, unique in a map (`semantic`, `friction`, ...).
    fn name(&self) -> &str;
    /// Plugin kind, used to rebuild the layer from a map file.
    fn kind(&self) -> &'static str;
    /// Names of the layers whose posteriors this layer reads.
    fn reads(&self) -> Vec<String> {
        Vec::new()
    }
    /// What a cell holds (see [`CellKind`]).
    fn cell_kind(&self) -> CellKind;
    /// `f32` statistics per cell.
    fn channels(&self) -> usize;
    /// Why this scan carries no evidence for this layer (`None`: it does). A
    /// skipped layer is left alone; `fresh[k]` says whether the k-th layer of
    /// [`Layer::reads`] takes the scan. By default every scan is used.
    fn skips(&self, _scan: &PreparedScan, _fresh: &[bool]) -> Option<String> {
        None
    }
    /// Rejects a scan this layer takes but cannot use, before any layer changes.
    fn check(&self, scan: &PreparedScan, compat: Compat) -> Result<()>;
    /// Says what this scan adds to the layer: its training points and their
    /// evidence, through `folds` (the map folds them into the layer's grid).
    fn update(&self, ctx: &UpdateContext, folds: &mut Folds) -> Result<()>;
    /// The posterior of one cell's statistics.
    fn posterior<'s>(&self, stats: &'s [f32]) -> Posterior<'s>;
    /// State, class, mean and variance of a cell (`None`: unallocated block).
    fn value(&self, stats: Option<&[f32]>) -> CellValue;
    /// Just the state; layers override it when it is cheaper than [`Layer::value`].
    fn state(&self, stats: Option<&[f32]>) -> CellState {
        self.value(stats).state
    }
    /// Parameters, to be saved with the map and given back to the plugin on load.
    fn params(&self) -> serde_json::Value;
    /// Class names (categorical layers).
    fn class_names(&self) -> Vec<String> {
        Vec::new()
    }
}
