//! One scan's evidence: in-range hits whose field value is finite.

use mlmap_core::{Folds, Support, UpdateContext};

pub fn fold(ctx: &UpdateContext, folds: &mut Folds, field: &str) {
    let scan = ctx.scan;
    let Some(values) = scan.hits.fields.get(field) else { return };
    let (positions, f): (Vec<[f32; 3]>, Vec<f32>) =
        scan.in_range_hits().filter(|&i| values[i].is_finite()).map(|i| (scan.hits.positions[i], values[i])).unzip();
    let support = Support::from(ctx.compat);
    folds.add(support, positions, |i| [(0, 1.0), (1, f[i])]);
}
