//! Tests of a world with moving objects: they move with the frames as the seed
//! says, the sensors see them where they are at that frame, and a world
//! without any renders exactly as before moving objects existed.

use std::sync::OnceLock;

use super::classes::class;
use super::tests::{bits, small_config};
use super::*;

fn moving_config() -> SyntheticConfig {
    let mut config = SyntheticConfig { scans: 8, ..small_config() };
    config.moving.cars = 6;
    config.moving.pedestrians = 8;
    config
}

fn moving_world() -> &'static SyntheticWorld {
    static WORLD: OnceLock<SyntheticWorld> = OnceLock::new();
    WORLD.get_or_init(|| SyntheticWorld::generate(&moving_config()).expect("moving world generates"))
}

/// FNV-1a over LiDAR sweeps 0, 3 and 5 and camera frame 4 (colour, depth,
/// predicted classes).
fn digest(world: &SyntheticWorld) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: u32| {
        h ^= v as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    };
    for i in [0, 3, 5] {
        bits(&world.lidar(i)).into_iter().for_each(&mut eat);
    }
    let camera = world.camera(4);
    camera.rgbd.rgb.iter().for_each(|&b| eat(b as u32));
    camera.rgbd.depth.iter().for_each(|d| eat(d.to_bits()));
    camera.pred_class.iter().for_each(|&c| eat(c as u32));
    h
}

#[test]
fn a_world_without_moving_objects_renders_as_before_they_existed() {
    // The digest of `small_config()`'s world at commit d219018, before `moving` was added.
    const BEFORE: u64 = 0x1b43_0e97_ffb8_1e8c;
    let world = SyntheticWorld::generate(&small_config()).expect("generates");
    assert!(!world.has_moving_objects() && world.moving_objects(2).is_empty());
    assert_eq!(digest(&world), BEFORE);
    // Speeds and offsets move nothing without objects.
    let mut config = small_config();
    config.moving.car_speed = 20.0;
    config.moving.frame_interval_s = 0.1;
    config.moving.seed_offset = 5;
    assert_eq!(digest(&SyntheticWorld::generate(&config).expect("generates")), BEFORE);
    assert_ne!(digest(moving_world()), BEFORE, "moving objects are seen");
}

#[test]
fn objects_move_with_the_frames_as_the_seed_says_and_keep_clear() {
    let world = moving_world();
    let again = SyntheticWorld::generate(&moving_config()).expect("generates");
    let mut offset = moving_config();
    offset.moving.seed_offset = 1;
    let other = SyntheticWorld::generate(&offset).expect("generates");
    let centers = |w: &SyntheticWorld, i: usize| w.moving_objects(i).iter().map(|o| o.center()).collect::<Vec<_>>();
    for i in 0..world.len() {
        assert_eq!(centers(world, i), centers(&again, i), "frame {i}");
        assert_ne!(centers(world, i), centers(&other, i), "frame {i}: another offset, other traffic");
        assert_eq!(world.pose(i), other.pose(i), "the static world does not change");
        let objects = world.moving_objects(i);
        assert_eq!(objects.len(), 14);
        let sensor = world.pose(i).translation();
        for (k, o) in objects.iter().enumerate() {
            assert_eq!(o.id, k);
            assert!(!o.contains(sensor), "frame {i}: object {k} holds the LiDAR");
            let (lo, hi) = o.bounds();
            for p in &objects[k + 1..] {
                assert!(
                    !p.overlaps_box(lo, hi) || !o.overlaps_box(p.bounds().0, p.bounds().1),
                    "frame {i}: {k} meets {}",
                    p.id
                );
            }
            // No solid of the scene through the middle of it, along its axes.
            let (c, h, (sin, cos)) = (o.center(), o.half_extents(), o.yaw().sin_cos());
            let axes = [([cos, sin, 0.0], h[0]), ([-sin, cos, 0.0], h[1]), ([0.0, 0.0, 1.0], h[2])];
            for (d, reach) in axes {
                for sign in [1.0, -1.0] {
                    let hit = world.cast_ray(c, d.map(|v| sign * v), reach);
                    assert!(hit.is_none() || sign < 0.0 && d[2] > 0.0, "frame {i}: {o:?} holds {hit:?}");
                }
            }
        }
        if i > 0 {
            for (a, b) in world.moving_objects(i - 1).iter().zip(&objects) {
                let step = (b.center()[0] - a.center()[0]).hypot(b.center()[1] - a.center()[1]);
                let fastest = match a.kind {
                    MovingKind::Car => 1.1 * 6.0,
                    MovingKind::Pedestrian => 1.2 * 1.4,
                };
                assert!(step > 0.5 && step <= fastest + 1e-9, "frame {i}: {:?} moved {step} m", a.kind);
            }
        }
    }
    let p = world.moving_objects(3)[0].center();
    assert_eq!(world.moving_object_at(p, 3).map(|o| o.id), Some(0));
    assert!(world.moving_object_at(p, 5).is_none_or(|o| o.id != 0), "car 0 has left");
}

/// Whether `p` lies on the surface of the box (within `eps` m), computed here
/// from the box's centre, extents and yaw.
fn on_surface(o: &MovingObject, p: [f64; 3], eps: f64) -> bool {
    let (c, h, (s, k)) = (o.center(), o.half_extents(), o.yaw().sin_cos());
    let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
    let q = [k * dx + s * dy, -s * dx + k * dy, p[2] - c[2]];
    let inside = (0..3).all(|a| q[a].abs() <= h[a] + eps);
    inside && (0..3).any(|a| (q[a].abs() - h[a]).abs() <= eps)
}

#[test]
fn lidar_returns_lie_on_the_objects_where_they_are_at_that_frame() {
    let world = moving_world();
    let mut seen = 0;
    for i in 0..world.len() {
        let frame = world.lidar(i);
        let objects = world.moving_objects(i);
        let origin = frame.scan.origin;
        let labels = frame.scan.labels.as_ref().expect("labels");
        let mut elsewhere = 0;
        let mut on_objects = 0;
        for (k, (&p, &moving)) in frame.surface_points.iter().zip(&frame.on_moving_object).enumerate() {
            let on_some = objects.iter().any(|o| on_surface(o, p, ON_SURFACE));
            assert_eq!(moving, on_some, "frame {i} return {k} at {p:?}");
            if !moving {
                continue;
            }
            on_objects += 1;
            assert_eq!((frame.truth[k].class, frame.truth[k].traversable), (class::CAR, false));
            assert!(labels[k] < NUM_CLASSES);
            // The object stands in front of whatever the static scene has along the ray.
            let d = [p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]];
            let range = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if let Some((behind, _)) = world.cast_ray(origin, d, 40.0) {
                let t = ((behind[0] - origin[0]).powi(2)
                    + (behind[1] - origin[1]).powi(2)
                    + (behind[2] - origin[2]).powi(2))
                .sqrt();
                assert!(t >= range - 1e-6, "frame {i}: the scene at {t} m is in front of the object at {range} m");
            }
            if i + 2 < world.len() {
                let object = objects.iter().position(|o| on_surface(o, p, ON_SURFACE)).expect("on an object");
                elsewhere += world.moving_objects(i + 2)[object].contains(p) as usize;
            }
        }
        assert_eq!(
            elsewhere, 0,
            "frame {i}: {elsewhere} of {on_objects} returns still on their object two frames later"
        );
        seen += on_objects;
    }
    assert!(seen > 2000, "the LiDAR sees the objects: {seen} returns");
}

#[test]
fn the_camera_sees_the_objects_where_the_world_without_them_has_the_scene() {
    let world = moving_world();
    let still = SyntheticWorld::generate(&SyntheticConfig { moving: MovingConfig::default(), ..moving_config() })
        .expect("generates");
    let mut changed = 0;
    for i in 0..world.len() {
        let (a, b) = (world.camera(i), still.camera(i));
        for k in 0..a.truth_class.len() {
            if a.truth_class[k] != b.truth_class[k] || a.rgbd.depth[k] != b.rgbd.depth[k] {
                assert_eq!(a.truth_class[k] as u32, class::CAR, "frame {i} pixel {k}");
                assert!(
                    b.rgbd.depth[k] == 0.0 || a.rgbd.depth[k] < b.rgbd.depth[k] + 1e-3,
                    "frame {i} pixel {k}: in front"
                );
                changed += 1;
            }
        }
    }
    assert!(changed > 500, "{changed} pixels show moving objects");
}

#[test]
fn shipped_moving_dataset_is_the_default_world_with_objects() {
    let read = |name: &str| -> serde_yaml_ng::Value {
        let path = format!("{}/../config/datasets/{name}", env!("CARGO_MANIFEST_DIR"));
        serde_yaml_ng::from_str(&std::fs::read_to_string(&path).expect("dataset file")).expect("YAML")
    };
    let (moving, still) = (read("synthetic_moving.yaml"), read("synthetic.yaml"));
    let section: SyntheticConfig = serde_yaml_ng::from_value(moving["synthetic"].clone()).expect("synthetic section");
    let expected = MovingConfig { cars: 6, pedestrians: 8, ..MovingConfig::default() };
    assert_eq!(section, SyntheticConfig { moving: expected, ..SyntheticConfig::default() });
    for key in ["format", "label_set", "num_class", "scan_num"] {
        assert_eq!(moving[key], still[key], "{key}");
    }
    let world = SyntheticWorld::generate(&section).expect("the objects fit");
    assert_eq!(world.moving_objects(0).len(), 14);
}
