//! Integrating a scan with liboctomap's own ray casting (`insertPointCloud`).

use std::borrow::Cow;

use crate::error::Error;
use crate::ffi;
use crate::kind::TreeKind;
use crate::tree::Tree;

impl<K: TreeKind> Tree<K> {
    /// Casts a ray from `origin` to every point: the voxels it passes get a miss
    /// (`prob_miss`), the voxel it ends in a hit (`prob_hit`); a voxel hit and passed in
    /// the same scan counts as hit. With `max_range`, points farther than that from the
    /// origin only clear space up to `max_range` and mark nothing occupied. Non-finite
    /// points are skipped. Points and origin are in the tree's frame, in metres.
    pub fn insert_point_cloud(
        &mut self,
        points: &[[f32; 3]],
        origin: [f64; 3],
        max_range: Option<f64>,
    ) -> Result<(), Error> {
        let [x, y, z] = origin;
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            return Err(Error::OutOfBounds { x, y, z });
        }
        let points = finite_points(points);
        // OctoMap's convention: a negative range means unlimited.
        let max_range = max_range.filter(|range| *range >= 0.0).unwrap_or(-1.0);
        ffi::insert_point_cloud(self.native_mut(), points.as_flattened(), x, y, z, max_range)
            .map_err(|exception| Error::octomap("inserting a point cloud", exception))
    }
}

/// liboctomap turns coordinates into voxel keys with an int cast, which is undefined for
/// NaN, so non-finite points never reach it. Copies only when there is something to drop.
fn finite_points(points: &[[f32; 3]]) -> Cow<'_, [[f32; 3]]> {
    let is_finite = |point: &[f32; 3]| point.iter().all(|c| c.is_finite());
    if points.iter().all(is_finite) {
        Cow::Borrowed(points)
    } else {
        Cow::Owned(points.iter().copied().filter(is_finite).collect())
    }
}
