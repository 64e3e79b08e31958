//! Dense ground-truth points on every visible surface of the scene extent, for
//! voxel ground truth and evaluation.

use rayon::prelude::*;

use super::classes::SurfaceTruth;
use super::scene::{Scene, SurfaceRef};
use super::truth::outward_normal;

impl Scene {
    /// Points about `spacing` apart on the terrain and on every solid, within the
    /// scene extent, leaving out hidden ones (under the terrain, inside or on
    /// another solid), each with its truth. Order is deterministic.
    pub(crate) fn surface_samples(&self, spacing: f64) -> Vec<([f32; 3], SurfaceTruth)> {
        let (lo, hi) = self.extent;
        let inside = |p: [f64; 3]| p[0] >= lo[0] && p[0] <= hi[0] && p[1] >= lo[1] && p[1] <= hi[1];
        let nx = ((hi[0] - lo[0]) / spacing).floor() as usize + 1;
        let ny = ((hi[1] - lo[1]) / spacing).floor() as usize + 1;
        let terrain: Vec<([f32; 3], SurfaceTruth)> = (0..ny)
            .into_par_iter()
            .flat_map_iter(|j| {
                let y = lo[1] + j as f64 * spacing;
                (0..nx).filter_map(move |i| {
                    let x = lo[0] + i as f64 * spacing;
                    let p = [x, y, self.terrain.height(x, y)];
                    let normal = self.terrain.normal(x, y);
                    (!self.hidden(p, normal, None)).then(|| (to_f32(p), self.truth_of(SurfaceRef::Terrain, p)))
                })
            })
            .collect();
        let solids: Vec<([f32; 3], SurfaceTruth)> = (0..self.primitives.len())
            .into_par_iter()
            .flat_map_iter(|i| {
                let index = i as u32;
                let shape = &self.primitives[i].shape;
                let samples = shape.sample_surface(spacing);
                samples
                    .into_iter()
                    .filter(move |&(p, _)| inside(p) && !self.hidden(p, outward_normal(shape, p), Some(index)))
                    .map(move |(p, face)| (to_f32(p), self.truth_of(SurfaceRef::Solid { index, face }, p)))
            })
            .collect();
        let mut out = terrain;
        out.extend(solids);
        out
    }
}

fn to_f32(p: [f64; 3]) -> [f32; 3] {
    [p[0] as f32, p[1] as f32, p[2] as f32]
}
