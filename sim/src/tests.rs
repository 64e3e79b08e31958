//! Tests of the whole world: determinism, ground truth, sensors, network.

use mlmap_core::TRAVERSABILITY;
use std::sync::OnceLock;

use super::classes::class;
use super::*;

/// A smaller world than the default (fewer rays), shared by the tests.
pub(crate) fn small_config() -> SyntheticConfig {
    SyntheticConfig {
        scans: 6,
        lidar: LidarConfig { azimuth_steps: 512, ..LidarConfig::default() },
        camera: CameraConfig {
            width: 128,
            height: 96,
            fx: 80.0,
            fy: 80.0,
            cx: 63.5,
            cy: 47.5,
            ..CameraConfig::default()
        },
        ..SyntheticConfig::default()
    }
}

fn small_world() -> &'static SyntheticWorld {
    static WORLD: OnceLock<SyntheticWorld> = OnceLock::new();
    WORLD.get_or_init(|| SyntheticWorld::generate(&small_config()).expect("small world generates"))
}

/// Every bit of a sweep: points, labels, traversability, friction.
pub(crate) fn bits(frame: &LidarFrame) -> Vec<u32> {
    let mut out: Vec<u32> = frame.scan.points.iter().flat_map(|p| p.map(f32::to_bits)).collect();
    out.extend(frame.scan.labels.iter().flatten());
    out.extend(frame.scan.field(TRAVERSABILITY).into_iter().flatten().map(|v| v.to_bits()));
    out.extend(frame.scan.fields["friction"].iter().map(|v| v.to_bits()));
    out
}

#[test]
fn same_seed_gives_identical_frames_whatever_the_thread_count() {
    let config = small_config();
    let render = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        pool.install(|| {
            let world = SyntheticWorld::generate(&config).expect("generates");
            let camera = world.camera(2);
            (
                bits(&world.lidar(2)),
                camera.rgbd.rgb,
                camera.rgbd.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>(),
                camera.pred_class,
            )
        })
    };
    let one = render(1);
    let three = render(3);
    assert!(one == three, "outputs differ between 1 and 3 threads");
    assert_eq!(bits(&small_world().lidar(2)), one.0);
}

#[test]
fn different_seeds_give_different_worlds() {
    let mut config = small_config();
    config.seed = 8;
    let other = SyntheticWorld::generate(&config).expect("generates");
    let a = small_world().lidar(1);
    let b = other.lidar(1);
    assert!(a.scan.points != b.scan.points);
    assert!(small_world().pose(0) != other.pose(0) || a.scan.labels != b.scan.labels);
}

#[test]
fn network_accuracies_are_realised_and_fusion_has_something_to_gain() {
    let world = small_world();
    let (mut n, mut semantic_right, mut trav_right) = (0usize, 0usize, 0usize);
    let (mut near, mut near_wrong, mut far, mut far_wrong) = (0usize, 0usize, 0usize, 0usize);
    let mut friction_error = (0.0f64, 0usize);
    for i in 0..world.len() {
        let frame = world.lidar(i);
        let labels = frame.scan.labels.as_ref().expect("labels");
        let trav = frame.scan.field(TRAVERSABILITY).expect("traversability");
        let friction = &frame.scan.fields["friction"];
        for (k, truth) in frame.truth.iter().enumerate() {
            n += 1;
            let right = labels[k] == truth.class;
            semantic_right += right as usize;
            trav_right += ((trav[k] == 1.0) == truth.traversable) as usize;
            let range = frame.scan.points[k].map(|v| v as f64 * v as f64).iter().sum::<f64>().sqrt();
            // Compare like with like: far points are mostly easy buildings.
            let ground = matches!(truth.class, class::ROAD | class::TERRAIN);
            if ground && range < 8.0 {
                near += 1;
                near_wrong += !right as usize;
            } else if ground && range > 20.0 {
                far += 1;
                far_wrong += !right as usize;
            }
            assert_eq!(truth.friction.is_nan(), friction[k].is_nan());
            if !friction[k].is_nan() {
                friction_error.0 += ((friction[k] - truth.friction) as f64).powi(2);
                friction_error.1 += 1;
            }
        }
        let camera = world.camera(i);
        let labelled = camera.truth_class.iter().filter(|&&c| c != 0).count();
        let right = camera.truth_class.iter().zip(&camera.pred_class).filter(|(t, p)| **t != 0 && t == p).count();
        let accuracy = right as f64 / labelled as f64;
        assert!((accuracy - 0.8).abs() < 0.01, "camera frame {i}: semantic accuracy {accuracy}");
    }
    let semantic = semantic_right as f64 / n as f64;
    let traversability = trav_right as f64 / n as f64;
    assert!((semantic - 0.8).abs() < 0.01, "semantic accuracy {semantic}");
    assert!((traversability - 0.85).abs() < 0.01, "traversability accuracy {traversability}");
    let (near_rate, far_rate) = (near_wrong as f64 / near as f64, far_wrong as f64 / far as f64);
    assert!(far_rate > near_rate + 0.1, "errors grow with range: near {near_rate}, far {far_rate}");
    let rms = (friction_error.0 / friction_error.1 as f64).sqrt();
    assert!((rms - 0.05).abs() < 0.005, "friction noise {rms}");
}

#[test]
fn lidar_truth_matches_truth_at_of_the_noiseless_points() {
    let world = small_world();
    for i in [0, 3, 5] {
        let frame = world.lidar(i);
        assert!(frame.truth.len() > 5000, "frame {i} has {} returns", frame.truth.len());
        for (k, (p, truth)) in frame.surface_points.iter().zip(&frame.truth).enumerate() {
            let found = world.truth_at(*p, 1e-4);
            assert_eq!(found, Some(*truth), "frame {i} return {k} at {p:?}");
        }
        // The noisy sensor-frame points are the noiseless ones plus range noise.
        let pose = world.pose(i);
        for (q, p) in frame.scan.map_points().iter().zip(&frame.surface_points) {
            let d = ((q[0] as f64 - p[0]).powi(2) + (q[1] as f64 - p[1]).powi(2) + (q[2] as f64 - p[2]).powi(2)).sqrt();
            assert!(d < 0.15, "noise {d}");
        }
        assert_eq!(frame.scan.origin, pose.translation());
    }
}

#[test]
fn flat_road_is_traversable_and_walls_curbs_and_mud_are_not() {
    let world = small_world();
    let at_ground = |x: f64, y: f64| world.truth_at([x, y, world.ground_height(x, y)], 0.01).expect("ground");
    let road = at_ground(-15.0, 0.5);
    assert_eq!((road.class, road.traversable), (class::ROAD, true));
    assert!((road.friction - 0.8).abs() < 0.031);
    let sidewalk = at_ground(-15.0, 5.0);
    assert_eq!((sidewalk.class, sidewalk.traversable), (class::SIDEWALK, true));
    // On the curb, and on the road right next to it: the 0.15 m step is too high.
    let curb = at_ground(-15.0, 3.55);
    assert_eq!((curb.class, curb.traversable), (class::CURB, false));
    let by_curb = at_ground(-15.0, 3.42);
    assert_eq!((by_curb.class, by_curb.traversable), (class::ROAD, false));
    let marks = world.landmarks();
    let [wx, wy] = marks.wall_center;
    let wall = world.truth_at([wx, wy + 0.15, 0.8], 0.01).expect("wall face");
    assert_eq!((wall.class, wall.traversable), (class::WALL, false));
    assert!(wall.friction.is_nan());
    let [mx, my] = marks.muds[1];
    let mud = at_ground(mx, my);
    assert_eq!((mud.class, mud.traversable), (class::MUD, false));
    // Stair treads (0.1 m risers) are walkable in their middle.
    let stairs = at_ground(marks.stairs_x, -6.0 - 0.3 * 1.5);
    assert_eq!((stairs.class, stairs.traversable), (class::STAIRS, true));
    // The gap in the sidewalk lets the robot onto the gravel path.
    let gap = at_ground(marks.gap_x, 5.0);
    assert_eq!((gap.class, gap.traversable), (class::GRAVEL, true));
}

#[test]
fn steep_slope_is_untraversable_and_gentle_slope_is_traversable() {
    let world = small_world();
    let marks = world.landmarks();
    let [sx, sy] = marks.steep_slope;
    let steep = world.truth_at([sx, sy, world.ground_height(sx, sy)], 0.01).expect("hill");
    assert!(class_is_traversable(steep.class), "class {} is semantically traversable", steep.class);
    assert!(!steep.traversable);
    let [gx, gy] = marks.gentle_slope;
    let gentle = world.truth_at([gx, gy, world.ground_height(gx, gy)], 0.01).expect("hill");
    assert!(gentle.traversable, "{gentle:?}");
}

/// The route of a world is on traversable road or gravel with a clear corridor
/// around the robot (nothing solid within 0.5 m of its body).
fn assert_route_is_clear(world: &SyntheticWorld) {
    let seed = world.config().seed;
    for p in world.route().iter().step_by(5) {
        let g = world.ground_height(p[0], p[1]);
        let truth = world.truth_at([p[0], p[1], g], 0.01).expect("ground");
        assert!(truth.traversable, "seed {seed}, route point {p:?}: {truth:?}");
        assert!(matches!(truth.class, class::ROAD | class::GRAVEL), "seed {seed}, route point {p:?}: {truth:?}");
        for h in [0.5, 1.0, 1.5] {
            let blocked = world
                .scene
                .primitives
                .iter()
                .any(|prim| !prim.slab && prim.shape.signed_distance([p[0], p[1], g + h]) < 0.5);
            assert!(!blocked, "seed {seed}, route point {p:?}: a solid within 0.5 m at height {h}");
        }
    }
    for i in 0..world.len() {
        let t = world.pose(i).translation();
        let mount = world.config().lidar.mount_height;
        assert!((t[2] - world.ground_height(t[0], t[1]) - mount).abs() < 1e-9);
    }
}

#[test]
fn trajectory_stays_on_clear_traversable_ground_for_many_seeds_and_sizes() {
    assert_route_is_clear(small_world());
    for seed in 0..12 {
        let mut config = small_config();
        config.seed = seed;
        config.size = match seed % 3 {
            0 => MIN_SIZE,
            1 => [56.0, 48.0],
            _ => [120.0, 70.0],
        };
        assert_route_is_clear(&SyntheticWorld::generate(&config).expect("generates"));
    }
}

#[test]
fn a_long_drive_runs_the_length_of_the_street_on_clear_ground() {
    let mut config = small_config();
    config.size = [2000.0, 48.0];
    config.scans = 2000;
    let world = SyntheticWorld::generate(&config).expect("a 2 km world generates");
    assert_route_is_clear(&world);
    let x = |i: usize| world.pose(i).translation()[0];
    assert!(
        x(world.len() - 1) - x(0) > 1600.0,
        "the drive covers most of the street: {} to {}",
        x(0),
        x(world.len() - 1)
    );
    let step = (1..world.len()).map(|i| (x(i) - x(i - 1)).abs()).fold(0.0f64, f64::max);
    assert!(step < 2.0, "frames at most 2 m apart along x, got {step}");
    // Street furniture all the way along: the last frame sees as much as the first.
    let (first, last) = (world.lidar(0).scan.points.len(), world.lidar(world.len() - 1).scan.points.len());
    assert!(last > first / 2 && first > 1000, "{first} points at the start, {last} at the end");
}

#[test]
fn camera_depth_back_projects_onto_surfaces_and_agrees_with_lidar_geometry() {
    let mut config = small_config();
    config.camera.depth_noise_std = 0.0;
    let world = SyntheticWorld::generate(&config).expect("generates");
    for i in [1, 4] {
        let cam = world.camera(i);
        let (mut checked, mut classes_agree) = (0, 0);
        for v in (0..cam.rgbd.height).step_by(3) {
            for u in (0..cam.rgbd.width).step_by(3) {
                let k = v * cam.rgbd.width + u;
                let z = cam.rgbd.depth[k] as f64;
                if z == 0.0 {
                    assert_eq!(cam.truth_traversable[k], NO_SURFACE);
                    continue;
                }
                let optical =
                    [(u as f64 - cam.rgbd.cx) / cam.rgbd.fx * z, (v as f64 - cam.rgbd.cy) / cam.rgbd.fy * z, z];
                let p = cam.rgbd.camera_to_world.apply(optical);
                let truth = world.truth_at(p, 2e-3 * z.max(1.0)).unwrap_or_else(|| panic!("pixel ({u}, {v}) at {p:?}"));
                checked += 1;
                classes_agree += (truth.class == cam.truth_class[k] as u32) as usize;
            }
        }
        assert!(checked > 500);
        assert!(classes_agree as f64 > 0.995 * checked as f64, "{classes_agree} of {checked}");
    }
    // The same surfaces are seen by the LiDAR: its returns in front of the camera
    // project to pixels whose depth agrees.
    let lidar = world.lidar(1);
    let cam = world.camera(1);
    let to_cam = cam.rgbd.camera_to_world.inverse();
    let (mut compared, mut agree) = (0, 0);
    for p in lidar.surface_points.iter().step_by(2) {
        let q = to_cam.apply(*p);
        if q[2] < 1.0 {
            continue;
        }
        let u = (cam.rgbd.fx * q[0] / q[2] + cam.rgbd.cx).round();
        let v = (cam.rgbd.fy * q[1] / q[2] + cam.rgbd.cy).round();
        if u < 0.0 || v < 0.0 || u >= cam.rgbd.width as f64 || v >= cam.rgbd.height as f64 {
            continue;
        }
        let depth = cam.rgbd.depth[v as usize * cam.rgbd.width + u as usize] as f64;
        compared += 1;
        agree += ((depth - q[2]).abs() < 0.05 * q[2] + 0.05) as usize;
    }
    assert!(compared > 1000, "{compared}");
    assert!(agree as f64 > 0.85 * compared as f64, "{agree} of {compared}");
}

#[test]
fn surface_samples_cover_every_class_and_lie_on_surfaces() {
    let world = small_world();
    let samples = world.surface_samples(0.25);
    assert!(samples.len() > 30_000, "{}", samples.len());
    let mut seen = [0usize; NUM_CLASSES as usize];
    for (p, t) in &samples {
        seen[t.class as usize] += 1;
        let (lo, hi) = world.extent();
        assert!(p[0] as f64 >= lo[0] && p[0] as f64 <= hi[0] && p[1] as f64 >= lo[1] && p[1] as f64 <= hi[1]);
    }
    for c in &CLASSES[1..] {
        assert!(seen[c.id as usize] > 0, "no samples of {}", c.name);
    }
    for (p, t) in samples.iter().step_by(97) {
        let q = p.map(|v| v as f64);
        let found = world.truth_at(q, 1e-3).unwrap_or_else(|| panic!("sample {q:?} off every surface"));
        assert_eq!(found.class, t.class, "sample {q:?}");
    }
}

#[test]
fn lidar_scan_has_the_documented_layout() {
    let world = small_world();
    let frame = world.lidar(0);
    let n = frame.scan.len();
    assert_eq!(frame.scan.labels.as_ref().map(Vec::len), Some(n));
    assert_eq!(frame.scan.field(TRAVERSABILITY).map(Vec::len), Some(n));
    assert_eq!(frame.scan.fields["friction"].len(), n);
    assert_eq!(frame.surface_points.len(), n);
    assert!(frame.scan.field(TRAVERSABILITY).into_iter().flatten().all(|&v| v == 0.0 || v == 1.0));
    assert!(frame.scan.labels.iter().flatten().all(|&c| c > 0 && c < NUM_CLASSES));
    let max_range = world.config().lidar.max_range as f32 + 0.2;
    assert!(frame.scan.points.iter().all(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() < max_range));
}

#[test]
fn scan_source_serves_scans_and_truth() {
    use mlmap_datasets::ScanSource;
    let world = small_world();
    let source: &dyn ScanSource = world;
    assert_eq!(source.len(), 6);
    let scan = source.scan(2).expect("scan");
    let truth = source.ground_truth(2).expect("truth").expect("has truth");
    assert_eq!(scan.len(), truth.len());
    let err = source.scan(6).expect_err("out of range").to_string();
    assert!(err.contains("no scan 6") && err.contains("seed 7"), "{err}");
    assert!(source.describe().contains("synthetic world"));
}

#[test]
fn camera_source_frames_carry_the_truth_and_scans_the_network() {
    use mlmap_datasets::{CameraSource, ScanSource, WorldTruth};
    let world = small_world();
    let camera = SyntheticCamera::new(SyntheticWorld::generate(&small_config()).expect("generates"), 2);
    assert_eq!(camera.len(), 6);
    let rendered = world.camera(1);
    let frame = camera.frame(1).expect("frame");
    assert_eq!(frame.depth, rendered.rgbd.depth);
    let pixels = frame.valid_pixels(camera.max_depth(), 2);
    assert_eq!(
        pixels.len(),
        (0..96)
            .step_by(2)
            .flat_map(|v| (0..128).step_by(2).map(move |u| v * 128 + u))
            .filter(|&k| rendered.rgbd.depth[k] > 0.0)
            .count()
    );
    let scan = camera.scan(1).expect("scan");
    let truth = camera.ground_truth(1).expect("truth").expect("has truth");
    let at = |image: &[u8]| -> Vec<u32> { pixels.iter().map(|&k| image[k] as u32).collect() };
    assert_eq!((scan.labels.as_ref(), &truth), (Some(&at(&rendered.pred_class)), &at(&rendered.truth_class)));
    assert!(camera.frame(6).expect_err("out of range").to_string().contains("no scan 6"));

    let truth_frame = world.truth_frame(1).expect("truth frame");
    let traversable = truth_frame.frame.traversability.expect("true traversability");
    for k in pixels {
        assert_eq!(traversable[k], rendered.truth_traversable[k] as f32);
        assert_eq!(truth_frame.segmentation[k], rendered.pred_traversable[k] as f32);
    }
}

#[test]
fn shipped_dataset_file_lists_the_defaults() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../config/datasets/synthetic.yaml");
    let text = std::fs::read_to_string(path).expect("config/datasets/synthetic.yaml exists");
    let value: serde_yaml_ng::Value = serde_yaml_ng::from_str(&text).expect("YAML");
    assert_eq!(value["format"].as_str(), Some("synthetic"));
    let section: SyntheticConfig = serde_yaml_ng::from_value(value["synthetic"].clone()).expect("synthetic section");
    assert_eq!(section, SyntheticConfig::default());
    assert_eq!(value["scan_num"].as_u64(), Some(section.scans as u64));
    // Every field is written out, not left to the defaults.
    let written = serde_yaml_ng::to_value(SyntheticConfig::default()).expect("serialises");
    assert_eq!(strip_numbers(&value["synthetic"]), strip_numbers(&written));
}

/// The keys of a YAML tree (values replaced), to compare which fields are present.
fn strip_numbers(v: &serde_yaml_ng::Value) -> serde_yaml_ng::Value {
    match v {
        serde_yaml_ng::Value::Mapping(m) => {
            serde_yaml_ng::Value::Mapping(m.iter().map(|(k, v)| (k.clone(), strip_numbers(v))).collect())
        }
        _ => serde_yaml_ng::Value::Null,
    }
}

/// Prints how long the default world takes and what its network realises
/// (run with `--ignored --nocapture` in release).
#[test]
#[ignore]
fn timing_and_accuracy_of_the_default_world() {
    let start = std::time::Instant::now();
    let world = SyntheticWorld::generate(&SyntheticConfig::default()).expect("default world");
    let generated = start.elapsed();
    let lidar: Vec<LidarFrame> = (0..world.len()).map(|i| world.lidar(i)).collect();
    let lidar_time = start.elapsed() - generated;
    let cameras: Vec<CameraFrame> = (0..world.len()).map(|i| world.camera(i)).collect();
    let camera_time = start.elapsed() - generated - lidar_time;
    let t = std::time::Instant::now();
    let samples = world.surface_samples(0.1);
    let samples_time = t.elapsed();
    println!(
        "threads {}: generate {:.3} s, {} LiDAR frames {:.3} s, {} camera frames {:.3} s, total {:.3} s; surface_samples(0.1) {} points in {:.3} s",
        rayon::current_num_threads(),
        generated.as_secs_f64(),
        lidar.len(),
        lidar_time.as_secs_f64(),
        cameras.len(),
        camera_time.as_secs_f64(),
        (generated + lidar_time + camera_time).as_secs_f64(),
        samples.len(),
        samples_time.as_secs_f64()
    );
    let (mut n, mut sem, mut trav, mut geo) = (0usize, 0usize, 0usize, 0usize);
    let mut class_counts = [[0usize; 3]; NUM_CLASSES as usize];
    for f in &lidar {
        let labels = f.scan.labels.as_ref().expect("labels");
        let tr = f.scan.field(TRAVERSABILITY).expect("traversability");
        for (k, truth) in f.truth.iter().enumerate() {
            n += 1;
            sem += (labels[k] == truth.class) as usize;
            trav += ((tr[k] == 1.0) == truth.traversable) as usize;
            geo += (truth.traversable != class_is_traversable(truth.class)) as usize;
            // (true positives, truth count, prediction count) per class
            class_counts[truth.class as usize][1] += 1;
            class_counts[labels[k] as usize][2] += 1;
            class_counts[truth.class as usize][0] += (labels[k] == truth.class) as usize;
        }
    }
    let (mut px, mut psem, mut ptrav) = (0usize, 0usize, 0usize);
    for c in &cameras {
        for k in 0..c.truth_class.len() {
            if c.truth_class[k] != 0 {
                px += 1;
                psem += (c.pred_class[k] == c.truth_class[k]) as usize;
                ptrav += (c.pred_traversable[k] == c.truth_traversable[k]) as usize;
            }
        }
    }
    println!(
        "LiDAR: {n} returns, semantic accuracy {:.4}, traversability accuracy {:.4}, {:.1}% untraversable by geometry only",
        sem as f64 / n as f64,
        trav as f64 / n as f64,
        100.0 * geo as f64 / n as f64
    );
    println!(
        "camera: {px} labelled pixels, semantic accuracy {:.4}, traversability accuracy {:.4}",
        psem as f64 / px as f64,
        ptrav as f64 / px as f64
    );
    for (c, [tp, truth, pred]) in class_counts.iter().enumerate().skip(1) {
        let iou = *tp as f64 / (truth + pred - tp).max(1) as f64;
        println!("  {:>10}: {truth:>7} points, IoU {iou:.3}", CLASSES[c].name);
    }
}
