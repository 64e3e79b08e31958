//! What layers ask for: each layer's training points with their evidence
//! terms ([`Folds`], [`FoldRequest`]), and the grid each is folded into.

use rayon::prelude::*;

use super::{IntegrateReport, Plan, Support};
use crate::geometry::Geometry;
use crate::grid::LayerGrid;
use crate::kernel::KernelTable;

/// A training point's evidence: `(channel, value)` terms; every cell the
/// point reaches gets `stats[channel] += k·value` for each term.
pub type Evidence<const T: usize> = [(usize, f32); T];

/// One layer's training points and their evidence, to be folded into its grid.
pub struct FoldRequest {
    pub(super) support: Support,
    pub(super) positions: Vec<[f32; 3]>,
    /// Terms per point.
    pub(super) stride: usize,
    /// Point `i`'s terms are `terms[i·stride..(i + 1)·stride]`.
    terms: Vec<(u32, f32)>,
}

impl FoldRequest {
    /// Evaluates `evidence` once per point. `k` is 0 for candidate cells outside
    /// the support, so values must be finite: adding `0·value` is then exact.
    pub fn new<const T: usize, E>(support: Support, positions: Vec<[f32; 3]>, evidence: E) -> Self
    where
        E: Fn(usize) -> Evidence<T> + Sync,
    {
        let terms: Vec<[(u32, f32); T]> =
            (0..positions.len()).into_par_iter().map(|i| evidence(i).map(|(c, v)| (c as u32, v))).collect();
        FoldRequest { support, positions, stride: T, terms: terms.into_flattened() }
    }

    pub fn support(&self) -> Support {
        self.support
    }

    pub fn positions(&self) -> &[[f32; 3]] {
        &self.positions
    }

    #[inline(always)]
    pub(super) fn terms_of(&self, point: usize) -> &[(u32, f32)] {
        &self.terms[point * self.stride..(point + 1) * self.stride]
    }

    /// Whether `other` folds exactly the same points with the same support.
    pub fn same_points(&self, other: &FoldRequest) -> bool {
        self.support == other.support && same_positions(&self.positions, &other.positions)
    }
}

/// The same point, bit for bit.
pub(super) fn same_point(a: &[f32; 3], b: &[f32; 3]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

pub(super) fn same_positions(a: &[[f32; 3]], b: &[[f32; 3]]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(p, q)| same_point(p, q))
}

/// The folds a layer asks for while it takes in one scan. The map runs them
/// once every layer of the same dependency level has given its own: layers
/// that fold the same points share one pass over them (one kernel evaluation
/// per cell for all of them).
#[derive(Default)]
pub struct Folds {
    requests: Vec<FoldRequest>,
    free_space: Vec<FreeSpaceTerm>,
}

/// Dense free space asked for by a layer: `value ×` the scan's free field
/// ([`super::FreeField`]) added to `channel`, after the layer's point folds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreeSpaceTerm {
    pub channel: usize,
    pub value: f32,
}

impl Folds {
    /// Asks for `evidence(i)` of every point `positions[i]` to be added to the
    /// layer's cells in reach. Cells see their points in index order, and a
    /// layer's folds run in the order it asks for them.
    pub fn add<const T: usize, E>(&mut self, support: Support, positions: Vec<[f32; 3]>, evidence: E)
    where
        E: Fn(usize) -> Evidence<T> + Sync,
    {
        if !positions.is_empty() {
            self.requests.push(FoldRequest::new(support, positions, evidence));
        }
    }

    /// Asks for the scan's dense free field (`free_space: dense`) times
    /// `value` in `channel`: every cell gets `value·∫k` along each beam's free
    /// segment within its reach.
    pub fn add_free_space(&mut self, channel: usize, value: f32) {
        self.free_space.push(FreeSpaceTerm { channel, value });
    }

    pub fn into_parts(self) -> (Vec<FoldRequest>, Vec<FreeSpaceTerm>) {
        (self.requests, self.free_space)
    }
}

/// A grid and the request to fold into it.
pub struct FoldTarget<'a> {
    pub grid: &'a mut LayerGrid,
    pub request: &'a FoldRequest,
}

/// Accumulates kernel-weighted evidence of `positions` into `grid` (see [`FoldRequest::new`]).
pub fn integrate<const T: usize, E>(
    grid: &mut LayerGrid,
    geometry: &Geometry,
    table: &KernelTable,
    support: Support,
    positions: &[[f32; 3]],
    evidence: E,
) -> IntegrateReport
where
    E: Fn(usize) -> Evidence<T> + Sync,
{
    if positions.is_empty() {
        return IntegrateReport::default();
    }
    let request = FoldRequest::new(support, positions.to_vec(), evidence);
    let before = grid.len();
    let plan = Plan::new(grid, geometry, table, support, positions);
    let report = plan.fold(&mut [FoldTarget { grid: &mut *grid, request: &request }], geometry, table)[0];
    IntegrateReport { blocks_created: grid.len() - before, ..report }
}
