//! One scan's evidence: in-range hits with their class plus free samples as class 0.

use mlmap_core::{Folds, FreeSpace, PreparedScan, Support, UpdateContext};

/// Training set of the semantic layer: `(positions, classes)`.
pub fn training_set(scan: &PreparedScan) -> (Vec<[f32; 3]>, Vec<u32>) {
    let labels = scan.hits.labels.as_deref().unwrap_or(&[]);
    let mut positions = Vec::with_capacity(scan.hits.len() + scan.free.len());
    let mut classes = Vec::with_capacity(positions.capacity());
    for i in scan.in_range_hits() {
        positions.push(scan.hits.positions[i]);
        classes.push(labels[i]);
    }
    positions.extend_from_slice(&scan.free);
    classes.resize(positions.len(), 0);
    (positions, classes)
}

pub fn fold(ctx: &UpdateContext, folds: &mut Folds, num_class: usize) {
    let (positions, classes) = training_set(ctx.scan);
    let support = Support::from(ctx.compat);
    // Classes ≥ num_class only pass `check` in la3dm mode, where the original ignores them.
    folds.add(support, positions, |i| {
        let c = classes[i] as usize;
        // A zero term still allocates the point's blocks, as the original does.
        if c < num_class {
            [(c, 1.0)]
        } else {
            [(0, 0.0)]
        }
    });
    if ctx.prepare.free_space == FreeSpace::Dense {
        folds.add_free_space(0, (1.0 / ctx.prepare.free_resolution) as f32);
    }
}
