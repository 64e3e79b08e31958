use mlmap_core::TRAVERSABILITY;
use std::collections::HashMap;

use super::npy::npy_bytes;
use super::*;
use crate::test_data::{assert_names_file, shared_data};

fn tartan_dir() -> Option<PathBuf> {
    let dir = shared_data()?.join("tartanair");
    if dir.is_dir() {
        Some(dir)
    } else {
        mlmap_core::testing::skip(&format!("TartanAir data not found at {}", dir.display()));
        None
    }
}

fn pose_line(dir: &Path, i: usize) -> [f64; 7] {
    let text = std::fs::read_to_string(dir.join("pose_left.txt")).unwrap();
    let line = text.lines().nth(i).unwrap();
    let v: Vec<f64> = line.split_whitespace().map(|t| t.parse().unwrap()).collect();
    v.try_into().unwrap()
}

#[test]
fn tartanair_shared_frames_load() {
    let Some(dir) = tartan_dir() else { return };
    let data = TartanAir::open(&dir, TartanAirOptions::default()).expect("opens");
    assert_eq!(data.len(), 2);
    for i in 0..2 {
        let frame = data.frame(i).expect("frame loads");
        assert_eq!((frame.width, frame.height), (640, 480));
        assert_eq!(frame.rgb.len(), 640 * 480 * 3);
        assert_eq!(frame.depth.len(), 640 * 480);
        assert!(frame.labels.is_none() && frame.traversability.is_none());
        let valid: Vec<f32> = frame.depth.iter().copied().filter(|&d| d != 0.0).collect();
        assert!(valid.len() > 640 * 480 / 2, "only {} valid depths", valid.len());
        assert!(valid.iter().all(|d| d.is_finite() && *d > 0.0));
        assert!(frame.rgb.iter().any(|&c| c != frame.rgb[0]), "image is not constant");
        let rgb = ScanSource::rgb(&data, i).expect("image reads").expect("TartanAir has images");
        assert_eq!((rgb.width, rgb.height, &rgb.rgb), (640, 480, &frame.rgb));
    }
    assert!(matches!(data.frame(2), Err(DatasetError::ScanIndex { index: 2, len: 2, .. })));
    assert!(data.describe().contains("2 frames"), "{}", data.describe());
}

#[test]
fn tartanair_camera_to_world_is_pose_times_optical_to_ned() {
    let Some(dir) = tartan_dir() else { return };
    let data = TartanAir::open(&dir, TartanAirOptions::default()).expect("opens");
    let p = pose_line(&dir, 0);
    let frame = data.frame(0).unwrap();
    let t = frame.camera_to_world;
    assert!(t.translation().iter().zip(&p[..3]).all(|(a, b)| (a - b).abs() < 1e-12), "{:?}", t.translation());
    let pose = Transform::from_translation_quaternion([p[0], p[1], p[2]], [p[3], p[4], p[5], p[6]]);
    let column = |m: &Transform, j: usize| m.rotation().column(j).into_owned();
    // Optical z (forward) → the pose's NED x axis; optical x (right) → NED y; optical y (down) → NED z.
    for (opt, ned) in [(2, 0), (0, 1), (1, 2)] {
        let (a, b) = (column(&t, opt), column(&pose, ned));
        assert!((a - b).amax() < 1e-12, "optical {opt} → {a:?}, NED {ned} = {b:?}");
    }
    let scan = ScanSource::scan(&data, 0).unwrap();
    assert_eq!(scan.origin, t.translation());
    assert_eq!(scan.to_map, t);
}

#[test]
fn tartanair_scans_back_project_and_overlap() {
    let Some(dir) = tartan_dir() else { return };
    let data = TartanAir::open(&dir, TartanAirOptions::default()).expect("opens");
    let frame = data.frame(0).unwrap();
    let scan0 = data.scan(0).unwrap();
    let expected = frame.depth.iter().filter(|&&d| d > 0.0 && d <= 40.0).count();
    assert_eq!(scan0.len(), expected);
    assert!(scan0.points.iter().all(|p| p[2] > 0.0 && p[2] <= 40.0 && p.iter().all(|c| c.is_finite())));
    // The centre pixel lies on the optical axis.
    let d = frame.depth[240 * 640 + 320];
    if d > 0.0 && d <= 40.0 {
        assert!(scan0.points.contains(&[0.0, 0.0, d]));
    }

    let sparse = TartanAir::open(&dir, TartanAirOptions { stride: 4, ..Default::default() }).unwrap();
    let coarse = sparse.scan(0).unwrap();
    assert!(coarse.len() * 10 < scan0.len() && coarse.len() * 20 > scan0.len(), "{} vs {}", coarse.len(), scan0.len());

    // Nearest neighbours in the world between the two nearby frames.
    let cell = 0.2f64;
    let key = |p: [f32; 3]| {
        [(p[0] as f64 / cell).floor() as i64, (p[1] as f64 / cell).floor() as i64, (p[2] as f64 / cell).floor() as i64]
    };
    let mut grid: HashMap<[i64; 3], Vec<[f32; 3]>> = HashMap::new();
    for p in data.scan(1).unwrap().map_points() {
        grid.entry(key(p)).or_default().push(p);
    }
    let queries = coarse.map_points();
    let mut close = 0;
    for &q in &queries {
        let k = key(q);
        let mut best = f32::INFINITY;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    for p in grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz]).into_iter().flatten() {
                        let d2 = (0..3).map(|j| (p[j] - q[j]).powi(2)).sum::<f32>();
                        best = best.min(d2);
                    }
                }
            }
        }
        if best < 0.2 * 0.2 {
            close += 1;
        }
    }
    let fraction = close as f64 / queries.len() as f64;
    eprintln!("{close} of {} frame-0 points within 0.2 m of frame 1 ({fraction:.3})", queries.len());
    assert!(fraction > 0.8, "only {fraction:.3} of the points overlap");
}

#[test]
fn tartanair_channels_come_from_label_folders() {
    let Some(src) = tartan_dir() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    for sub in ["image_left", "depth_left"] {
        std::fs::create_dir(dir.join(sub)).unwrap();
    }
    std::fs::copy(src.join("pose_left.txt"), dir.join("pose_left.txt")).unwrap();
    std::fs::copy(src.join("image_left/000000_left.png"), dir.join("image_left/000000_left.png")).unwrap();
    std::fs::copy(src.join("depth_left/000000_left_depth.npy"), dir.join("depth_left/000000_left_depth.npy")).unwrap();
    std::fs::create_dir(dir.join("seg_left")).unwrap();
    let labels: Vec<u8> = (0..640 * 480).map(|p| (p % 7) as u8).collect();
    std::fs::write(dir.join("seg_left/000000_left_seg.npy"), npy_bytes("|u1", (480, 640), &labels)).unwrap();
    std::fs::create_dir(dir.join("trav")).unwrap();
    let trav = image::GrayImage::from_fn(640, 480, |u, _| image::Luma([[0u8, 1, 255][u as usize % 3]]));
    trav.save(dir.join("trav/000000_left.png")).unwrap();

    let options = TartanAirOptions {
        semantic_folder: Some("seg_left".into()),
        traversability_folder: Some("trav".into()),
        stride: 2,
        ..Default::default()
    };
    let data = TartanAir::open(dir, options).unwrap();
    let frame = data.frame(0).unwrap();
    assert_eq!(frame.labels.as_ref().unwrap()[..8], [0, 1, 2, 3, 4, 5, 6, 0]);
    let t = frame.traversability.as_ref().unwrap();
    assert_eq!((t[0], t[1]), (0.0, 1.0));
    assert!(t[2].is_nan());
    let scan = data.scan(0).unwrap();
    assert_eq!(scan.labels.as_ref().unwrap().len(), scan.len());
    assert_eq!(scan.field(TRAVERSABILITY).unwrap().len(), scan.len());
    // Frame 1 has no label file: an error naming the expected file.
    std::fs::copy(src.join("depth_left/000001_left_depth.npy"), dir.join("depth_left/000001_left_depth.npy")).unwrap();
    let err = data.scan(1).unwrap_err();
    assert_names_file(&err, &dir.join("seg_left/000001_left.png"));

    // An absent folder just gives no channel.
    let options = TartanAirOptions { semantic_folder: Some("nowhere".into()), ..Default::default() };
    let data = TartanAir::open(dir, options).unwrap();
    assert!(data.scan(0).unwrap().labels.is_none());
    assert!(data.describe().contains("nowhere/ (absent)"), "{}", data.describe());
}

#[test]
fn tartanair_errors_name_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let poses = dir.join("pose_left.txt");
    let options = TartanAirOptions::default;

    let err = TartanAir::open(dir, options()).unwrap_err();
    assert_names_file(&err, &poses);
    std::fs::write(&poses, "").unwrap();
    assert_names_file(&TartanAir::open(dir, options()).unwrap_err(), &poses);
    std::fs::write(&poses, "1 2 3 0 0 0 1\n1 2 3 0 0 1\n").unwrap();
    let err = TartanAir::open(dir, options()).unwrap_err();
    assert!(matches!(err, DatasetError::TokenCount { line: 2, expected: 7, found: 6, .. }), "{err}");
    assert_names_file(&err, &poses);
    std::fs::write(&poses, "1 2 3 0 0 0 1\n1 2 x 0 0 0 1\n").unwrap();
    let err = TartanAir::open(dir, options()).unwrap_err();
    assert!(matches!(err, DatasetError::NotANumber { line: 2, .. }), "{err}");
    std::fs::write(&poses, "1 2 3 0 0 0 0\n").unwrap();
    assert!(TartanAir::open(dir, options()).unwrap_err().to_string().contains(":1: pose quaternion"));

    std::fs::write(&poses, "1 2 3 0 0 0 1\n\n").unwrap();
    let data = TartanAir::open(dir, options()).unwrap();
    assert_eq!(data.len(), 1);
    assert!(TartanAir::open(dir, TartanAirOptions { stride: 0, ..Default::default() }).is_err());
    // Missing depth file, then bad depth files.
    assert_names_file(&data.scan(0).unwrap_err(), &data.depth_path(0));
    std::fs::create_dir(dir.join("depth_left")).unwrap();
    let depth = data.depth_path(0);
    for bytes in [b"\x93NUMPX\x01\x00".to_vec(), npy_bytes("<i2", (2, 2), &[0; 8]), npy_bytes("<f4", (2, 2), &[0; 15])]
    {
        std::fs::write(&depth, bytes).unwrap();
        assert_names_file(&data.scan(0).unwrap_err(), &depth);
    }
    // Depth loads, the image is missing or the wrong size.
    let values: Vec<u8> = [1.0f32, f32::NAN, -2.0, 50.0].iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(&depth, npy_bytes("<f4", (2, 2), &values)).unwrap();
    let scan = data.scan(0).unwrap();
    assert_eq!(scan.points, vec![[(0.0 - 320.0) / 320.0, -240.0 / 320.0, 1.0]]);
    assert_names_file(&data.frame(0).unwrap_err(), &data.image_path(0));
    std::fs::create_dir(dir.join("image_left")).unwrap();
    image::RgbImage::new(3, 2).save(data.image_path(0)).unwrap();
    let err = data.frame(0).unwrap_err();
    assert_names_file(&err, &data.image_path(0));
    assert!(err.to_string().contains("3x2"), "{err}");
    image::RgbImage::new(2, 2).save(data.image_path(0)).unwrap();
    let frame = data.frame(0).unwrap();
    assert_eq!(frame.depth, vec![1.0, 0.0, 0.0, 50.0]);
    std::fs::write(data.image_path(0), b"not a png").unwrap();
    assert_names_file(&data.frame(0).unwrap_err(), &data.image_path(0));
}
