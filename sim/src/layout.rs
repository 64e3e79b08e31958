//! The scene layout: where the road, sidewalks, curbs, stairs, buildings, walls,
//! cars, poles, trees, bushes, the park with its hill, gravel path and mud go.
//!
//! The arrangement is fixed so that every world has all features and the robot's
//! route passes them; the seed jitters positions, sizes and counts. With x along
//! the road and y across it (scene centred on the origin, half extents X, Y):
//!
//! ```text
//!  y = +Y  ─ park wall ─────────── hill (gentle west side, steep east side) ── shed
//!          trees, bushes, mud        gravel path (route) ══════════════════▶ end
//!  y = 6   ═══ sidewalk ══ gap ══ sidewalk ═══ lamp poles ══════════════════
//!  y = 3.5 ─── curb ───── ↑route ──────────────────────────────────────────
//!          start ▶ ══ road (route on the north lane) ══╝          parked cars
//!  y = -3.5 ── curb ───────────────────────────────────────────────────────
//!  y = -6  ═══ sidewalk ═══════ stairs ═════════════════════════════════════
//!          garden wall, trees   porch     bushes, trees
//!  y < -10 ── building row ────────────────────────────────────────────────
//! ```

use super::classes::class;
use super::ground::{GroundMap, MudPatch};
use super::hash::{key, LayoutRng, Stream};
use super::primitives::{Cylinder, Ellipsoid, OrientedBox, Primitive, Shape};
use super::terrain::{Bump, Hill, Terrain};
use super::trajectory::smooth_curve;

/// Fixed cross-section of the street (m).
pub(crate) const ROAD_HALF_WIDTH: f64 = 3.5;
pub(crate) const CURB_WIDTH: f64 = 0.15;
/// Height of sidewalk and curb tops above the road: a 0.15 m curb is higher than
/// the default 0.12 m step limit, so curbs are untraversable.
pub(crate) const SLAB_TOP: f64 = 0.15;
pub(crate) const SIDEWALK_OUTER: f64 = 6.0;
const VERGE_HEIGHT: f64 = 0.12;
const SLAB_BOTTOM: f64 = -0.3;
/// Half-width of the gap in the north sidewalk where the gravel path meets the road.
pub(crate) const GAP_HALF_WIDTH: f64 = 1.5;
const PATH_HALF_WIDTH: f64 = 1.2;
/// Stair riser (below the default step limit) and tread depth (m).
const STAIR_RISE: f64 = 0.1;
const STAIR_TREAD: f64 = 0.3;
const STAIR_STEPS: usize = 4;
/// Longest piece a slab is built from (m).
const SLAB_PIECE: f64 = 4.0;

/// Everything the generator decided, before acceleration structures are built.
pub(crate) struct Layout {
    pub terrain: Terrain,
    pub ground: GroundMap,
    pub primitives: Vec<Primitive>,
    /// Control points of the robot's route (start on the road, end in the park).
    pub route: Vec<[f64; 2]>,
    pub landmarks: Landmarks,
}

/// Named places of a generated world, for tests and examples that need to know
/// where a feature is.
#[derive(Clone, Debug, PartialEq)]
pub struct Landmarks {
    /// x of the gap in the north sidewalk.
    pub gap_x: f64,
    /// Centre of the garden wall (ground plane); its faces are 0.15 m to either side in y.
    pub wall_center: [f64; 2],
    /// x of the stairs from the south sidewalk (y = -6 m) up to the porch.
    pub stairs_x: f64,
    /// A point in the middle of the hill's steep face.
    pub steep_slope: [f64; 2],
    /// A point in the middle of the hill's gentle slope.
    pub gentle_slope: [f64; 2],
    /// Centres of the mud patches.
    pub muds: Vec<[f64; 2]>,
}

/// Builds the scene for half extents `half = [X, Y]`; straight street features
/// run `margin` beyond the extent so that no sensor sees them end.
pub(crate) fn build(seed: u64, half: [f64; 2], margin: f64) -> Layout {
    let [hx, hy] = half;
    let mut rng = LayoutRng::new(seed);
    let far = hx + margin;

    let gap_x = -0.1 * hx + rng.jitter(1.0);
    let hill = Hill {
        plateau_start_x: 0.3 * hx + rng.jitter(1.5),
        plateau_length: 4.0,
        gentle_run: 12.0,
        steep_run: 2.5,
        center_y: (hy - 4.0).max(20.0),
        half_width: 2.0,
        lateral_run: 7.0,
        height: 2.0,
    };
    let (steep_lo, steep_hi) = hill.steep_face_x();
    let landmarks_hill =
        ([(steep_lo + steep_hi) / 2.0, hill.center_y], [hill.plateau_start_x - hill.gentle_run / 2.0, hill.center_y]);
    let bumps = (0..8)
        .map(|_| Bump {
            x: rng.range(-hx + 2.0, hx - 2.0),
            y: rng.range(12.0, hy - 1.0),
            radius: rng.range(1.5, 3.0),
            amplitude: rng.range(0.08, 0.25),
        })
        .collect();
    let terrain = Terrain {
        road_half_width: ROAD_HALF_WIDTH,
        verge_height: VERGE_HEIGHT,
        verge_rise: 1.0,
        relief_start: SIDEWALK_OUTER,
        relief_full: SIDEWALK_OUTER + 1.5,
        relief_key: key(seed, Stream::TerrainNoise, 0),
        relief_scale: 1.5,
        relief_amplitude: 0.03,
        park_start: SIDEWALK_OUTER,
        park_full: SIDEWALK_OUTER + 3.0,
        hill,
        bumps,
    };

    // The gravel path starts at the road in the sidewalk gap and crosses the park.
    let path_y = 9.3;
    let path_control = vec![
        [gap_x, 3.0],
        [gap_x, 7.2],
        [gap_x + 3.0, path_y],
        [0.25 * hx + rng.jitter(1.0), path_y + rng.jitter(0.4)],
        [0.55 * hx + rng.jitter(1.0), path_y + rng.jitter(0.4)],
        [0.85 * hx, path_y],
        [hx + 6.0, path_y],
    ];
    let path = smooth_curve(&path_control, 0.25);
    let route = vec![
        [-0.85 * hx, 1.6],
        [gap_x - 7.0, 1.6],
        [gap_x - 2.2, 2.3],
        [gap_x, 5.0],
        path_control[1],
        path_control[2],
        path_control[3],
        path_control[4],
        path_control[5],
    ];
    let muds = vec![
        MudPatch { center: [gap_x + 9.0 + rng.jitter(2.0), 7.2], radii: [1.8, 0.6], angle: rng.jitter(0.1) },
        MudPatch {
            center: [0.6 * hx + rng.jitter(2.0), 12.0 + rng.jitter(0.5)],
            radii: [2.2, 1.0],
            angle: rng.jitter(0.4),
        },
        MudPatch {
            center: [gap_x - 7.0 + rng.jitter(2.0), 13.5 + rng.jitter(1.0)],
            radii: [2.0, 1.4],
            angle: rng.jitter(0.4),
        },
    ];
    let mud_centers = muds.iter().map(|m| m.center).collect();
    let ground =
        GroundMap::new(ROAD_HALF_WIDTH, path.clone(), PATH_HALF_WIDTH, muds, key(seed, Stream::FrictionField, 0));

    let mut b = Builder { primitives: Vec::new(), rng, terrain: &terrain };
    b.street(far, gap_x);
    let (stairs_x, facade_y) = b.buildings(hx, hy);
    b.stairs(stairs_x, facade_y);
    let wall_center = b.garden_wall(hx);
    b.park_wall(hx, hy, terrain.hill.plateau_start_x - terrain.hill.gentle_run);
    b.cars(hx, gap_x, stairs_x);
    b.lamp_poles(hx, gap_x, stairs_x);
    b.street_trees(hx, stairs_x);
    b.shed(hx, hy);
    b.park_vegetation(hx, hy, &ground, (steep_lo, steep_hi));
    let primitives = b.primitives;

    Layout {
        landmarks: Landmarks {
            gap_x,
            wall_center,
            stairs_x,
            steep_slope: landmarks_hill.0,
            gentle_slope: landmarks_hill.1,
            muds: mud_centers,
        },
        terrain,
        ground,
        primitives,
        route,
    }
}

struct Builder<'a> {
    primitives: Vec<Primitive>,
    rng: LayoutRng,
    terrain: &'a Terrain,
}

impl Builder<'_> {
    fn push(&mut self, shape: Shape, class: u32, slab: bool) {
        let style = self.rng.next_u64();
        self.primitives.push(Primitive { shape, class, slab, style });
    }

    /// A raised walkable slab, cut along x into pieces of at most
    /// [`SLAB_PIECE`] so that a ray tests only the pieces in the cells it passes
    /// (the cuts are invisible: touching faces are hidden, their edges have no jump).
    fn slab(&mut self, x: [f64; 2], y: [f64; 2], top: f64, class: u32) {
        let pieces = ((x[1] - x[0]) / SLAB_PIECE).ceil().max(1.0) as usize;
        for k in 0..pieces {
            let x0 = x[0] + (x[1] - x[0]) * k as f64 / pieces as f64;
            let x1 = x[0] + (x[1] - x[0]) * (k + 1) as f64 / pieces as f64;
            let shape = Shape::Box(OrientedBox::from_bounds([x0, y[0], SLAB_BOTTOM], [x1, y[1], top]));
            self.push(shape, class, true);
        }
    }

    /// Curbs and sidewalks on both sides; the north ones leave a gap for the path.
    fn street(&mut self, far: f64, gap_x: f64) {
        let curb = [ROAD_HALF_WIDTH, ROAD_HALF_WIDTH + CURB_WIDTH];
        let walk = [ROAD_HALF_WIDTH + CURB_WIDTH, SIDEWALK_OUTER];
        for xs in [[-far, gap_x - GAP_HALF_WIDTH], [gap_x + GAP_HALF_WIDTH, far]] {
            self.slab(xs, curb, SLAB_TOP, class::CURB);
            self.slab(xs, walk, SLAB_TOP, class::SIDEWALK);
        }
        self.slab([-far, far], [-curb[1], -curb[0]], SLAB_TOP, class::CURB);
        self.slab([-far, far], [-walk[1], -walk[0]], SLAB_TOP, class::SIDEWALK);
    }

    /// A row of buildings south of the street; returns the x of the stairs and
    /// the facade of the building they lead to.
    fn buildings(&mut self, hx: f64, hy: f64) -> (f64, f64) {
        // Beside the road part of the route, so the sensors see the steps.
        let stairs_target = -0.3 * hx;
        let mut x = -hx - 2.0;
        let mut blocks = Vec::new();
        while x < hx + 2.0 {
            let width = self.rng.range(8.0, 14.0);
            let facade = -10.5 - self.rng.range(0.0, 1.5);
            let height = self.rng.range(6.0, 14.0);
            blocks.push((x, width, facade, height));
            x += width + self.rng.range(2.5, 4.5);
        }
        let stairs_block = blocks
            .iter()
            .enumerate()
            .min_by(|a, b| {
                let da = (a.1 .0 + a.1 .1 / 2.0 - stairs_target).abs();
                let db = (b.1 .0 + b.1 .1 / 2.0 - stairs_target).abs();
                da.total_cmp(&db)
            })
            .map_or(0, |(i, _)| i);
        let mut stairs = (stairs_target, -10.5);
        for (i, &(x0, width, facade, height)) in blocks.iter().enumerate() {
            let facade = if i == stairs_block { -10.5 } else { facade };
            if i == stairs_block {
                stairs = (x0 + width / 2.0, facade);
            }
            let shape = Shape::Box(OrientedBox::from_bounds([x0, -hy - 3.0, -1.0], [x0 + width, facade, height]));
            self.push(shape, class::BUILDING, false);
        }
        stairs
    }

    /// Stairs from the south sidewalk up to a porch in front of a door: one slab
    /// per tread, each from its riser to the next one (so no two solids share a
    /// visible face); the porch reaches 0.8 m into the building so its back edge
    /// is hidden.
    fn stairs(&mut self, x: f64, facade_y: f64) {
        let xs = [x - 1.6, x + 1.6];
        let back = facade_y - 0.8;
        for i in 1..=STAIR_STEPS + 1 {
            let front = -SIDEWALK_OUTER - (i - 1) as f64 * STAIR_TREAD;
            let rear = if i <= STAIR_STEPS { front - STAIR_TREAD } else { back };
            let top = SLAB_TOP + i as f64 * STAIR_RISE;
            let class = if i <= STAIR_STEPS { class::STAIRS } else { class::SIDEWALK };
            self.slab(xs, [rear, front], top, class);
        }
    }

    fn garden_wall(&mut self, hx: f64) -> [f64; 2] {
        let (x0, x1, y) = (-0.9 * hx, -0.55 * hx + self.rng.jitter(1.0), -9.0);
        let shape = Shape::Box(OrientedBox::from_bounds([x0, y - 0.15, -0.5], [x1, y + 0.15, 1.25]));
        self.push(shape, class::WALL, false);
        [(x0 + x1) / 2.0, y]
    }

    fn park_wall(&mut self, hx: f64, hy: f64, hill_start_x: f64) {
        let (x0, x1, y) = (-hx + 1.0, hill_start_x - 1.0, hy - 0.6);
        if x1 > x0 + 2.0 {
            let shape = Shape::Box(OrientedBox::from_bounds([x0, y - 0.18, -0.5], [x1, y + 0.18, 1.8]));
            self.push(shape, class::WALL, false);
        }
    }

    /// Parked cars: a row on the south lane, leaving the view of the stairs free,
    /// and a few on the north lane past the gap (the route uses the north lane
    /// before the gap).
    fn cars(&mut self, hx: f64, gap_x: f64, stairs_x: f64) {
        let mut x = -hx + self.rng.range(2.0, 5.0);
        while x < hx - 3.0 {
            if (x - stairs_x).abs() > 4.5 {
                self.car(x, -2.2);
            }
            x += self.rng.range(7.0, 12.0);
        }
        let mut x = gap_x + 8.0 + self.rng.range(0.0, 3.0);
        while x < hx - 3.0 {
            self.car(x, 2.2);
            x += self.rng.range(10.0, 16.0);
        }
    }

    fn car(&mut self, x: f64, y: f64) {
        let yaw = self.rng.jitter(0.04);
        let style = self.rng.next_u64();
        let body = OrientedBox::new([x, y, 0.65], [2.15, 0.88, 0.4], yaw);
        let cabin_center = body.to_world([-0.3, 0.0, 0.63]);
        let cabin = OrientedBox::new(cabin_center, [1.1, 0.78, 0.23], yaw);
        for part in [body, cabin] {
            self.primitives.push(Primitive { shape: Shape::Box(part), class: class::CAR, slab: false, style });
        }
    }

    /// Street lamps on both sidewalks: a pole with an arm over the road.
    fn lamp_poles(&mut self, hx: f64, gap_x: f64, stairs_x: f64) {
        for side in [1.0, -1.0] {
            let mut x = -hx + self.rng.range(2.0, 6.0);
            while x < hx - 1.0 {
                let blocked = if side > 0.0 { (x - gap_x).abs() < 2.5 } else { (x - stairs_x).abs() < 2.5 };
                if !blocked {
                    let y = side * 5.4;
                    let pole = Cylinder { x, y, radius: 0.08, z0: -0.3, z1: 5.5 };
                    self.push(Shape::Cylinder(pole), class::POLE, false);
                    let arm =
                        OrientedBox::from_bounds([x - 0.06, y.min(y - side), 5.38], [x + 0.06, y.max(y - side), 5.48]);
                    self.push(Shape::Box(arm), class::POLE, false);
                }
                x += self.rng.range(10.0, 12.0);
            }
        }
    }

    fn tree(&mut self, x: f64, y: f64) {
        let ground = self.terrain.height(x, y);
        let trunk_height = self.rng.range(2.4, 3.4);
        let radius = self.rng.range(0.14, 0.24);
        let trunk = Cylinder { x, y, radius, z0: ground - 0.5, z1: ground + trunk_height };
        self.push(Shape::Cylinder(trunk), class::TRUNK, false);
        let r = self.rng.range(1.5, 2.3);
        let rz = self.rng.range(1.2, 1.8);
        let crown = Ellipsoid {
            center: [x, y, ground + trunk_height + 0.7 * rz],
            radii: [r, r * self.rng.range(0.85, 1.15), rz],
        };
        self.push(Shape::Ellipsoid(crown), class::VEGETATION, false);
    }

    fn bush(&mut self, x: f64, y: f64) {
        let ground = self.terrain.height(x, y);
        let rz = self.rng.range(0.45, 0.8);
        let radii = [self.rng.range(0.6, 1.2), self.rng.range(0.6, 1.2), rz];
        self.push(Shape::Ellipsoid(Ellipsoid { center: [x, y, ground + 0.55 * rz], radii }), class::VEGETATION, false);
    }

    /// Trees along the south verge and bushes before the buildings.
    fn street_trees(&mut self, hx: f64, stairs_x: f64) {
        let mut x = -hx + self.rng.range(2.0, 4.0);
        while x < hx - 1.0 {
            if (x - stairs_x).abs() > 3.5 {
                let y = -7.8 + self.rng.jitter(0.3);
                self.tree(x, y);
            }
            x += self.rng.range(7.5, 10.5);
        }
        for _ in 0..5 {
            let x = self.rng.range(-hx + 2.0, hx - 2.0);
            if (x - stairs_x).abs() > 3.5 {
                let y = -9.6 + self.rng.jitter(0.3);
                self.bush(x, y);
            }
        }
    }

    fn shed(&mut self, hx: f64, hy: f64) {
        let (x, y) = (0.72 * hx + self.rng.jitter(1.0), hy - 3.5);
        let ground = self.terrain.height(x, y);
        let shape = Shape::Box(OrientedBox::new([x, y, ground + 0.9], [2.5, 1.75, 2.1], self.rng.jitter(0.3)));
        self.push(shape, class::BUILDING, false);
    }

    /// Trees and bushes scattered over the park, off the path, the mud and the
    /// steep face, not too close to each other.
    fn park_vegetation(&mut self, hx: f64, hy: f64, ground: &GroundMap, steep: (f64, f64)) {
        let mut placed: Vec<[f64; 2]> = Vec::new();
        let trees = ((2.0 * hx * (hy - SIDEWALK_OUTER)) / 130.0).round() as usize;
        let bushes = trees + 2;
        for (count, clearance, spacing) in [(trees, 3.0, 4.5), (bushes, 2.2, 2.5)] {
            let mut done = 0;
            for _attempt in 0..count * 40 {
                if done == count {
                    break;
                }
                let p = [self.rng.range(-hx + 1.5, hx - 1.5), self.rng.range(SIDEWALK_OUTER + 2.5, hy - 1.5)];
                let on_path = ground.distance_to_path(p[0], p[1], clearance).is_some();
                let in_mud = ground.muds.iter().any(|m| {
                    ((p[0] - m.center[0]) / (m.radii[0] + 1.0)).powi(2)
                        + ((p[1] - m.center[1]) / (m.radii[1] + 1.0)).powi(2)
                        < 1.0
                });
                let on_steep = p[0] > steep.0 - 1.0 && p[0] < steep.1 + 1.0;
                let crowded = placed.iter().any(|q| (q[0] - p[0]).hypot(q[1] - p[1]) < spacing);
                if on_path || in_mud || on_steep || crowded {
                    continue;
                }
                placed.push(p);
                if spacing > 3.0 {
                    self.tree(p[0], p[1]);
                } else {
                    self.bush(p[0], p[1]);
                }
                done += 1;
            }
        }
    }
}
