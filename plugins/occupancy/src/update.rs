//! One scan's occupancy evidence: in-range hits occupied, free samples free.

use mlmap_core::{Folds, Support, UpdateContext};

pub fn fold(ctx: &UpdateContext, folds: &mut Folds) {
    let scan = ctx.scan;
    let mut positions: Vec<[f32; 3]> = scan.in_range_hits().map(|i| scan.hits.positions[i]).collect();
    let hits = positions.len();
    positions.extend_from_slice(&scan.free);
    let support = Support::from(ctx.compat);
    folds.add(support, positions, |i| [(usize::from(i >= hits), 1.0)]);
}
