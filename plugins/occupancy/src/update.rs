//! One scan's occupancy evidence: in-range hits occupied, free samples (or
//! dense free segments) free.

use mlmap_core::{Folds, FreeSpace, Support, UpdateContext};

pub fn fold(ctx: &UpdateContext, folds: &mut Folds) {
    let scan = ctx.scan;
    let mut positions: Vec<[f32; 3]> = scan.in_range_hits().map(|i| scan.hits.positions[i]).collect();
    let hits = positions.len();
    positions.extend_from_slice(&scan.free);
    let support = Support::from(ctx.compat);
    folds.add(support, positions, |i| [(usize::from(i >= hits), 1.0)]);
    if ctx.prepare.free_space == FreeSpace::Dense {
        folds.add_free_space(1, (1.0 / ctx.prepare.free_resolution) as f32);
    }
}
