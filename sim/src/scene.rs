//! The assembled scene: terrain, material map and solids with their
//! acceleration structures, and ray casting against all of it.

use super::config::RobotConfig;
use super::grid::{CullGrid, GridGeometry};
use super::ground::GroundMap;
use super::layout::Layout;
use super::moving::{MovingKind, MovingObject};
use super::primitives::{Face, Primitive};
use super::terrain::Terrain;
use super::terrain_trace::TerrainTracer;

/// Cell size of the solids' culling grid (m).
const CULL_CELL: f64 = 2.0;

/// Which surface a point is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SurfaceRef {
    Terrain,
    Solid {
        index: u32,
        face: Face,
    },
    /// Moving object `index` of the frame's list.
    Moving {
        index: u32,
        kind: MovingKind,
        face: Face,
    },
}

/// The first surface along a ray.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Hit {
    pub t: f64,
    pub point: [f64; 3],
    pub normal: [f64; 3],
    pub surface: SurfaceRef,
}

pub(crate) struct Scene {
    pub terrain: Terrain,
    pub tracer: TerrainTracer,
    pub ground: GroundMap,
    pub primitives: Vec<Primitive>,
    pub grid: CullGrid,
    pub robot: RobotConfig,
    /// The scene extent `[lo, hi]` (ground truth samples cover this).
    pub extent: ([f64; 2], [f64; 2]),
}

impl Scene {
    /// Builds the acceleration structures over the extent plus `margin` (m), the
    /// farthest any sensor ray reaches beyond it.
    pub(crate) fn new(layout: Layout, extent: ([f64; 2], [f64; 2]), margin: f64, robot: RobotConfig) -> Self {
        let lo = [extent.0[0] - margin, extent.0[1] - margin];
        let hi = [extent.1[0] + margin, extent.1[1] + margin];
        let tracer = TerrainTracer::build(&layout.terrain, lo, hi);
        let footprints: Vec<_> = layout.primitives.iter().map(|p| p.shape.footprint_bounds()).collect();
        let grid = CullGrid::build(GridGeometry::covering(lo, hi, CULL_CELL), &footprints);
        Scene {
            terrain: layout.terrain,
            tracer,
            ground: layout.ground,
            primitives: layout.primitives,
            grid,
            robot,
            extent,
        }
    }

    /// The first surface hit by the ray `o + t·d` (`d` unit) with `t <= t_max`.
    pub(crate) fn cast(&self, o: [f64; 3], d: [f64; 3], t_max: f64) -> Option<Hit> {
        let mut best: Option<(f64, [f64; 3], u32, Face)> = None;
        self.grid.geometry.traverse(o, d, t_max, |cell, _t_in, t_out| {
            for &i in self.grid.in_cell(cell) {
                if let Some(hit) = self.primitives[i as usize].shape.intersect(o, d) {
                    if hit.t <= t_max && best.is_none_or(|b| hit.t < b.0) {
                        best = Some((hit.t, hit.normal, i, hit.face));
                    }
                }
            }
            // A hit inside this cell cannot be beaten by solids further along.
            best.is_none_or(|b| b.0 > t_out)
        });
        let solid_t = best.map_or(t_max, |b| b.0);
        let at = |t: f64| [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]];
        if let Some(t) = self.tracer.trace(&self.terrain, o, d, solid_t) {
            if best.is_none_or(|b| t < b.0) {
                let point = at(t);
                let normal = self.terrain.normal(point[0], point[1]);
                return Some(Hit { t, point, normal, surface: SurfaceRef::Terrain });
            }
        }
        best.map(|(t, normal, index, face)| Hit { t, point: at(t), normal, surface: SurfaceRef::Solid { index, face } })
    }

    /// The first surface hit by the ray among the scene and the frame's moving
    /// objects; without any it is [`Scene::cast`]. A tie goes to the scene.
    pub(crate) fn cast_among(&self, movers: &[MovingObject], o: [f64; 3], d: [f64; 3], t_max: f64) -> Option<Hit> {
        let mut best = self.cast(o, d, t_max);
        for (index, m) in movers.iter().enumerate() {
            let Some(hit) = m.shape.intersect(o, d) else {
                continue;
            };
            let closer = match best {
                Some(b) => hit.t < b.t,
                None => hit.t <= t_max,
            };
            if closer {
                let point = [o[0] + hit.t * d[0], o[1] + hit.t * d[1], o[2] + hit.t * d[2]];
                let surface = SurfaceRef::Moving { index: index as u32, kind: m.kind, face: hit.face };
                best = Some(Hit { t: hit.t, point, normal: hit.normal, surface });
            }
        }
        best
    }

    /// Height of the walkable ground at `(x, y)`: the terrain or the top of a
    /// raised slab (sidewalk, curb, stair tread, porch) over it, ignoring obstacles.
    pub(crate) fn ground_height(&self, x: f64, y: f64) -> f64 {
        let mut h = self.terrain.height(x, y);
        let (cx, cy) = self.grid.geometry.cell_of(x, y);
        for &i in self.grid.in_cell(cy * self.grid.geometry.nx + cx) {
            let p = &self.primitives[i as usize];
            if let (true, super::primitives::Shape::Box(b)) = (p.slab, &p.shape) {
                if b.footprint_contains(x, y) {
                    h = h.max(b.top());
                }
            }
        }
        h
    }
}
