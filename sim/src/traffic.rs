//! Where the moving objects go: seeded paths on the street and sidewalks, kept
//! clear of the solids, of each other and of the sensor.
//!
//! - Cars drive along the street's through lane (`y` = [`CAR_LANE_Y`], between
//!   the south row of parked cars and the robot's lane), one way, towards −x:
//!   oncoming traffic for the robot, which starts on the road heading +x. The
//!   lane is one car wide, so there is no traffic both ways.
//! - Pedestrians walk along a sidewalk, keeping to the side of their
//!   direction; every third one, from the first, comes along a sidewalk and
//!   crosses the street near the stairs (where no car is parked) to walk on
//!   along the other sidewalk.
//!
//! Each object passes a seeded point at a seeded time of the run, so it is seen
//! in some frames and has moved on by the last: the places it filled are free
//! at the end. A candidate path is drawn again (up to [`ATTEMPTS`] times) if,
//! at any frame or quarter frame of the run while it is within the scene and
//! its sensor margin, its box meets a solid of the scene (walkable slabs
//! aside) or another moving object, or, at a frame, lies within
//! [`SENSOR_CLEARANCE`] of the LiDAR.

use super::config::{MovingConfig, SyntheticConfig};
use super::error::SyntheticError;
use super::hash::{combine, key, LayoutRng, Stream};
use super::layout::Landmarks;
use super::moving::{Mover, MovingKind, Path};
use super::scene::Scene;

/// Centre line of the cars' lane (m): clear of the parked cars' edges at
/// |y| ≈ 1.23 and of the robot's lane at y = 1.6, and with the cars' sides
/// (y = −1.02, 0.78) off the planes of 0.05 m lattices, so that no truth cell
/// is decided by rounding.
pub(crate) const CAR_LANE_Y: f64 = -0.12;
/// Middle of the sidewalks (|y|, m) and how far walkers keep to one side of it.
const SIDEWALK_Y: f64 = 4.5;
const KEEP_TO_SIDE: f64 = 0.33;
/// Half-width of the band around the stairs' x where pedestrians cross (m).
const CROSSING_SPREAD: f64 = 1.2;
/// One pedestrian in this many crosses the street.
const CROSSING_EVERY: usize = 3;
/// Candidate paths drawn per object before giving up.
pub(crate) const ATTEMPTS: u64 = 200;
/// Closest an object's footprint comes to the LiDAR at a frame (m).
const SENSOR_CLEARANCE: f64 = 0.8;
/// Space kept between two objects' footprints (m): cars keep a car's distance.
const CAR_GAP: f64 = 1.0;
const PEDESTRIAN_GAP: f64 = 0.1;
/// Quarter-frame steps of the collision checks.
const SUBSTEPS: usize = 4;

/// What the planner needs to know of the world.
pub(crate) struct Street<'a> {
    pub scene: &'a Scene,
    pub landmarks: &'a Landmarks,
    /// The LiDAR's position at each frame.
    pub sensors: &'a [[f64; 3]],
    /// x range in which objects can be seen: the extent plus the sensor margin.
    pub visible_x: [f64; 2],
}

/// The three ways an object moves, in the order they are planned: crossing
/// pedestrians have the least room (a few metres of street at a few moments),
/// so the cars and walkers keep clear of them, not the other way round.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Role {
    Crossing,
    Car,
    Walker,
}

/// Plans `config.moving`'s objects; the list holds the cars, then the pedestrians.
pub(crate) fn plan(config: &SyntheticConfig, street: &Street<'_>) -> Result<Vec<Mover>, SyntheticError> {
    let moving = &config.moving;
    let base = key(config.seed, Stream::Moving, moving.seed_offset);
    let frames = street.sensors.len();
    let duration = frames.saturating_sub(1) as f64 * moving.frame_interval_s;
    let times: Vec<f64> = (0..=(frames.saturating_sub(1) * SUBSTEPS))
        .map(|k| k as f64 * moving.frame_interval_s / SUBSTEPS as f64)
        .collect();
    let half_x = street.scene.extent.1[0];
    let pedestrian_role = |n: usize| if n.is_multiple_of(CROSSING_EVERY) { Role::Crossing } else { Role::Walker };
    let mut slots: Vec<(usize, Role)> =
        (0..moving.cars).map(|_| Role::Car).chain((0..moving.pedestrians).map(pedestrian_role)).enumerate().collect();
    slots.sort_by_key(|&(slot, role)| (role, slot));
    let mut planned: Vec<Option<Mover>> = vec![None; slots.len()];
    let mut placed: Vec<Mover> = Vec::new();
    for (slot, role) in slots {
        let candidate = (0..ATTEMPTS).find_map(|attempt| {
            let mut rng = LayoutRng::from_key(combine(combine(base, slot as u64), attempt));
            let mover = match role {
                Role::Car => car(&mut rng, moving, half_x, duration),
                Role::Crossing => crossing(&mut rng, moving, duration, street.landmarks.stairs_x),
                Role::Walker => walker(&mut rng, moving, half_x, duration),
            };
            fits(&mover, &placed, street, &times, moving.frame_interval_s).then_some(mover)
        });
        let Some(mover) = candidate else {
            let kind = if role == Role::Car { MovingKind::Car } else { MovingKind::Pedestrian };
            let wanted = if role == Role::Car { moving.cars } else { moving.pedestrians };
            return Err(crowded(kind, placed.iter().filter(|m| m.kind == kind).count(), wanted));
        };
        placed.push(mover.clone());
        planned[slot] = Some(mover);
    }
    Ok(planned.into_iter().flatten().collect())
}

fn crowded(kind: MovingKind, placed: usize, wanted: usize) -> SyntheticError {
    let (field, what) = match kind {
        MovingKind::Car => ("synthetic.moving.cars", "cars"),
        MovingKind::Pedestrian => ("synthetic.moving.pedestrians", "pedestrians"),
    };
    SyntheticError::invalid(
        field,
        format!(
            "only {placed} of {wanted} {what} fit on this street without meeting each other, \
             the scene or the robot (fewer, or a longer street: synthetic.size[0])"
        ),
    )
}

/// A car passing a seeded point of the lane at a seeded time of the run.
fn car(rng: &mut LayoutRng, moving: &MovingConfig, half_x: f64, duration: f64) -> Mover {
    let speed = moving.car_speed * rng.range(0.9, 1.1);
    let (x, when) = (rng.range(-half_x, half_x), rng.range(0.0, duration));
    let path = Path::new(vec![[x + 1.0, CAR_LANE_Y], [x, CAR_LANE_Y]]);
    Mover { kind: MovingKind::Car, path, speed, start: 1.0 - speed * when }
}

/// A pedestrian along a sidewalk, keeping to the side of their direction so
/// that two who meet pass each other.
fn walker(rng: &mut LayoutRng, moving: &MovingConfig, half_x: f64, duration: f64) -> Mover {
    let (speed, side, heading) = pedestrian_draws(rng, moving);
    let y = side * SIDEWALK_Y + heading * side * KEEP_TO_SIDE;
    let (x, when) = (rng.range(-half_x, half_x), rng.range(0.0, duration));
    let path = Path::new(vec![[x - heading, y], [x, y]]);
    Mover { kind: MovingKind::Pedestrian, path, speed, start: 1.0 - speed * when }
}

/// A pedestrian along one sidewalk to the crossing near the stairs, across
/// the street from a time in the first 10–50 % of the run (so that a run of
/// 20 frames sees the whole crossing), and on along the other sidewalk.
fn crossing(rng: &mut LayoutRng, moving: &MovingConfig, duration: f64, stairs_x: f64) -> Mover {
    let (speed, side, heading) = pedestrian_draws(rng, moving);
    let x = stairs_x + rng.jitter(CROSSING_SPREAD);
    let (from, to) = (side * SIDEWALK_Y, -side * SIDEWALK_Y);
    let path = Path::new(vec![[x - heading, from], [x, from], [x, to], [x + heading, to]]);
    let when = rng.range(0.1, 0.5) * duration;
    let start = path.length_at(1) - speed * when;
    Mover { kind: MovingKind::Pedestrian, path, speed, start }
}

/// Walking speed, the sidewalk (+1 north, −1 south) and the direction along x.
fn pedestrian_draws(rng: &mut LayoutRng, moving: &MovingConfig) -> (f64, f64, f64) {
    let speed = moving.pedestrian_speed * rng.range(0.8, 1.2);
    let side = if rng.range(0.0, 1.0) < 0.5 { 1.0 } else { -1.0 };
    let heading = if rng.range(0.0, 1.0) < 0.5 { 1.0 } else { -1.0 };
    (speed, side, heading)
}

/// Whether `mover` keeps clear of the scene's solids, the objects placed
/// before it and the sensor while it can be seen.
fn fits(mover: &Mover, placed: &[Mover], street: &Street<'_>, times: &[f64], frame_interval: f64) -> bool {
    let visible = |(lo, hi): ([f64; 2], [f64; 2])| hi[0] > street.visible_x[0] && lo[0] < street.visible_x[1];
    let clear_of_sensors = street.sensors.iter().enumerate().all(|(i, s)| {
        let (lo, hi) = mover.footprint_at(i as f64 * frame_interval);
        let d = SENSOR_CLEARANCE;
        !(s[0] > lo[0] - d && s[0] < hi[0] + d && s[1] > lo[1] - d && s[1] < hi[1] + d)
    });
    clear_of_sensors
        && times.iter().all(|&t| {
            let own = mover.footprint_at(t);
            if !visible(own) {
                return true;
            }
            !hits_solid(mover, t, street.scene)
                && placed.iter().all(|other| {
                    let theirs = other.footprint_at(t);
                    let both_cars = mover.kind == MovingKind::Car && other.kind == MovingKind::Car;
                    let gap = if both_cars { CAR_GAP } else { PEDESTRIAN_GAP };
                    !visible(theirs) || !overlap(own, theirs, gap)
                })
        })
}

/// Whether the footprints come closer than `gap`.
fn overlap(a: ([f64; 2], [f64; 2]), b: ([f64; 2], [f64; 2]), gap: f64) -> bool {
    (0..2).all(|k| a.0[k] - gap < b.1[k] && b.0[k] - gap < a.1[k])
}

/// Whether the object's bounding box at `t` meets the bounding box of a solid
/// that is not a walkable slab (buildings, walls, parked cars, poles, trees).
fn hits_solid(mover: &Mover, t: f64, scene: &Scene) -> bool {
    let object = mover.at(t, scene, 0);
    let (lo, hi) = object.bounds();
    scene.grid.near_with_repeats([lo[0], lo[1]], [hi[0], hi[1]]).any(|i| {
        let p = &scene.primitives[i as usize];
        if p.slab {
            return false;
        }
        let (flo, fhi) = p.shape.footprint_bounds();
        let (zlo, zhi) = p.shape.vertical_bounds();
        overlap((flo, fhi), ([lo[0], lo[1]], [hi[0], hi[1]]), 0.0) && zlo < hi[2] && zhi > lo[2]
    })
}

#[cfg(test)]
mod tests {
    use crate::{MovingKind, SyntheticConfig, SyntheticWorld};

    #[test]
    fn more_objects_than_the_street_holds_are_an_error_naming_the_key() {
        let mut config = SyntheticConfig { scans: 10, ..SyntheticConfig::default() };
        config.moving.cars = 100;
        let err = SyntheticWorld::generate(&config).expect_err("100 cars do not fit a 56 m street").to_string();
        assert!(err.starts_with("synthetic.moving.cars: only ") && err.contains(" of 100 cars fit"), "{err}");
        config.moving.cars = 0;
        config.moving.pedestrians = 500;
        let err = SyntheticWorld::generate(&config).expect_err("500 pedestrians do not fit").to_string();
        assert!(err.starts_with("synthetic.moving.pedestrians: only "), "{err}");
    }

    #[test]
    fn cars_keep_their_lane_and_every_third_pedestrian_crosses_the_street() {
        let mut config = SyntheticConfig::default();
        config.moving.cars = 6;
        config.moving.pedestrians = 8;
        let world = SyntheticWorld::generate(&config).expect("the default moving world");
        let (first, last) = (world.moving_objects(0), world.moving_objects(world.len() - 1));
        assert_eq!(first.len(), 14);
        let mut crossed = 0;
        for (start, end) in first.iter().zip(&last) {
            let (a, b) = (start.center(), end.center());
            match start.kind {
                MovingKind::Car => {
                    assert!(
                        (a[1] - super::CAR_LANE_Y).abs() < 1e-9
                            && (start.yaw().abs() - std::f64::consts::PI).abs() < 1e-9
                    );
                    assert!(
                        b[0] < a[0] - 19.0 * 0.9 * 6.0 + 1e-6,
                        "a car drives towards -x at its speed: {a:?} -> {b:?}"
                    );
                }
                MovingKind::Pedestrian => {
                    assert!(a[1].abs() > 3.9 && a[1].abs() < 5.1, "starts on a sidewalk: {a:?}");
                    crossed += (a[1] * b[1] < 0.0) as usize;
                }
            }
        }
        // Pedestrians 0, 3 and 6 cross; the walkers stay on their side.
        assert_eq!(crossed, 3);
    }
}
