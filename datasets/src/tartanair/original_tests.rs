//! The original `tartanair_node` layout, on a tiny hand-made trajectory.

use mlmap_core::TRAVERSABILITY;

use super::*;
use crate::test_data::{assert_names_file, shared_data};

/// Frames 2 and 3 of a 3×2 camera with fx = fy = 1, cx = 1, cy = 0.
fn options() -> TartanAirOptions {
    TartanAirOptions { fx: 1.0, fy: 1.0, cx: 1.0, cy: 0.0, depth_scaling: 2000.0, ..TartanAirOptions::original() }
}

/// Pose line 2: at (1, 2, 3) in NED, turned 90° about NED z (down); line 3: the NED origin.
const POSES: &str = "9 9 9 0 0 0 1\n9 9 9 0 0 0 1\n1 2 3 0 0 0.7071067811865476 0.7071067811865476\n0 0 0 0 0 0 1\n";

fn save_grey16(path: &Path, values: Vec<u16>) {
    image::ImageBuffer::<image::Luma<u16>, _>::from_raw(3, 2, values).unwrap().save(path).unwrap();
}

fn save_grey8(path: &Path, values: Vec<u8>) {
    image::GrayImage::from_raw(3, 2, values).unwrap().save(path).unwrap();
}

/// Depth 2 m except pixel 3 (0.1 m: dropped, the original keeps `> 0.1`); semantics with
/// the dropped values 8 (pixel 4) and 255 (pixel 5); traversability 8 at pixel 1.
fn trajectory(dir: &Path) {
    std::fs::write(dir.join(POSES_FILE), POSES).unwrap();
    for sub in ["depth_left", "image_left", "seg_left", "traversability_gt"] {
        std::fs::create_dir(dir.join(sub)).unwrap();
    }
    for id in [2, 3] {
        save_grey16(&dir.join(format!("depth_left/{id:06}_left_depth.png")), vec![4000, 4000, 4000, 200, 4000, 4000]);
        save_grey8(&dir.join(format!("seg_left/{id:06}_left.png")), vec![5, 3, 7, 4, 8, 255]);
        save_grey8(&dir.join(format!("traversability_gt/{id:06}_left.png")), vec![1, 8, 0, 1, 1, 0]);
        let rgb = image::RgbImage::from_fn(3, 2, |u, v| image::Rgb([u as u8, v as u8, id as u8]));
        rgb.save(dir.join(format!("image_left/{id:06}_left.png"))).unwrap();
    }
}

fn close(a: [f32; 3], b: [f64; 3]) -> bool {
    a.iter().zip(b).all(|(x, y)| (*x as f64 - y).abs() < 1e-5)
}

#[test]
fn the_axis_changes_of_the_original_compose_as_the_spec_says() {
    assert_eq!(NED_TO_CAMERA_AXES.compose(&OPTICAL_TO_NED), Transform::IDENTITY, "P⁻¹ is OPTICAL_TO_NED");
    // G·P: NED (n, e, d) → (e, n, 1 − d).
    let world = TartanAirLayout::Original.world_from_ned();
    assert_eq!(world.apply([1.0, 2.0, 3.0]), [2.0, 1.0, -2.0]);
}

#[test]
fn scans_run_from_id_2_to_scan_num_with_the_original_drops() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    trajectory(dir);
    assert_eq!(TartanAirLayout::detect(dir), TartanAirLayout::Original);
    let data = TartanAir::open(dir, options()).unwrap();
    assert_eq!(data.len(), 2, "ids 2..=3 of four pose lines");
    assert_eq!(data.frame_id(0), 2);
    assert_eq!(data.depth_path(1), dir.join("depth_left/000003_left_depth.png"));
    assert_eq!(TartanAir::open(dir, TartanAirOptions { scan_num: Some(3), ..options() }).unwrap().len(), 2);
    assert_eq!(TartanAir::open(dir, TartanAirOptions { scan_num: Some(2), ..options() }).unwrap().len(), 1);
    let err = TartanAir::open(dir, TartanAirOptions { scan_num: Some(4), ..options() }).unwrap_err();
    assert_names_file(&err, &dir.join(POSES_FILE));
    assert!(err.to_string().contains("scan_num 4"), "{err}");

    let scan = data.scan(0).unwrap();
    // Pixel 3 is too near, pixels 4 and 5 carry the dropped semantic values 8 and 255.
    assert_eq!(scan.len(), 3);
    assert_eq!(scan.labels, Some(vec![6, 4, 8]), "class id = value + 1");
    let t = scan.field(TRAVERSABILITY).unwrap();
    assert_eq!((t[0], t[2]), (1.0, 0.0));
    assert!(t[1].is_nan(), "traversability 8 is no measurement");
    assert!(data.describe().contains("original layout"), "{}", data.describe());
}

#[test]
fn the_world_is_the_originals_z_up_frame() {
    let tmp = tempfile::tempdir().unwrap();
    trajectory(tmp.path());
    let data = TartanAir::open(tmp.path(), options()).unwrap();
    // By hand: optical (x, y, z) → NED body (z, x, y) → turned 90° about z: (−x, z, y)
    // → + (1, 2, 3) → P: (e, d, n) → G: (e, n, 1 − d).
    // Pixel (1, 0) at 2 m: optical (0, 0, 2) → (0, 2, 0) → (1, 4, 3) → (4, 1, −2).
    // Pixel (2, 0): optical (2, 0, 2) → (−2, 2, 0) → (−1, 4, 3) → (4, −1, −2).
    // Pixel (0, 0): optical (−2, 0, 2) → (2, 2, 0) → (3, 4, 3) → (4, 3, −2).
    let scan = data.scan(0).unwrap();
    let world = scan.map_points();
    for (p, expected) in world.iter().zip([[4.0, 3.0, -2.0], [4.0, 1.0, -2.0], [4.0, -1.0, -2.0]]) {
        assert!(close(*p, expected), "{p:?} vs {expected:?}");
    }
    assert!(close(scan.origin.map(|v| v as f32), [2.0, 1.0, -2.0]), "{:?}", scan.origin);
    // At the NED origin the camera stands 1 m up, looking along the horizontal, y-down → z-down.
    let t = data.camera_to_world(1).unwrap();
    assert_eq!(t.translation(), [0.0, 0.0, 1.0]);
    assert_eq!(t.rotate([0.0, 0.0, 1.0]), [0.0, 1.0, 0.0]);
    assert_eq!(t.rotate([0.0, 1.0, 0.0]), [0.0, 0.0, -1.0]);
}

#[test]
fn frames_and_rgb_images_of_the_original_layout() {
    let tmp = tempfile::tempdir().unwrap();
    trajectory(tmp.path());
    let data = TartanAir::open(tmp.path(), options()).unwrap();
    let frame = data.frame(1).unwrap();
    assert_eq!(frame.depth, vec![2.0, 2.0, 2.0, 0.0, 0.0, 0.0], "dropped pixels have no depth");
    assert_eq!(frame.labels, Some(vec![6, 4, 8, 5, 0, 0]));
    let rgb = ScanSource::rgb(&data, 1).unwrap().expect("TartanAir has images");
    assert_eq!((rgb.width, rgb.height), (3, 2));
    assert_eq!(rgb.rgb[..6], [0, 0, 3, 1, 0, 3], "pixels (0, 0) and (1, 0) of frame id 3");
    assert_eq!(frame.rgb, rgb.rgb);
    assert!(matches!(ScanSource::rgb(&data, 2), Err(DatasetError::ScanIndex { index: 2, .. })));
}

#[test]
fn bad_files_of_the_original_layout_are_errors_naming_them() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    trajectory(dir);
    let data = TartanAir::open(dir, options()).unwrap();
    let depth = data.depth_path(0);
    let good = std::fs::read(&depth).unwrap();
    std::fs::write(&depth, &good[..good.len() / 2]).unwrap();
    assert_names_file(&data.scan(0).unwrap_err(), &depth);
    save_grey8(&depth, vec![1; 6]);
    let err = data.scan(0).unwrap_err();
    assert_names_file(&err, &depth);
    assert!(err.to_string().contains("16-bit"), "{err}");
    std::fs::remove_file(&depth).unwrap();
    assert_names_file(&data.scan(0).unwrap_err(), &depth);

    let labels = dir.join("seg_left/000003_left.png");
    std::fs::remove_file(&labels).unwrap();
    assert_names_file(&data.scan(1).unwrap_err(), &labels);
    let image = data.image_path(1);
    std::fs::write(&image, b"\x89PNG\r\n").unwrap();
    assert_names_file(&data.rgb(1).unwrap_err(), &image);

    let poses = dir.join(POSES_FILE);
    std::fs::write(&poses, "0 0 0 0 0 0 1\n0 0 0 0 0 1\n").unwrap();
    let err = TartanAir::open(dir, options()).unwrap_err();
    assert!(matches!(err, DatasetError::TokenCount { line: 2, .. }), "{err}");
    assert_names_file(&err, &poses);
    let bad = TartanAirOptions { depth_scaling: 0.0, ..options() };
    assert!(TartanAir::open(dir, bad).unwrap_err().to_string().contains("depth_scaling"));
}

#[test]
fn raw_folders_are_detected_as_raw() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::create_dir(tmp.path().join("depth_left")).unwrap();
    std::fs::write(tmp.path().join("depth_left/000000_left_depth.npy"), b"").unwrap();
    assert_eq!(TartanAirLayout::detect(tmp.path()), TartanAirLayout::Raw);
    assert_eq!(TartanAirLayout::detect(&tmp.path().join("nowhere")), TartanAirLayout::Raw);
    assert_eq!("original".parse(), Ok(TartanAirLayout::Original));
    assert!("npy".parse::<TartanAirLayout>().is_err());
    let Some(data) = shared_data() else { return };
    let dir = data.join("tartanair");
    if dir.is_dir() {
        assert_eq!(TartanAirLayout::detect(&dir), TartanAirLayout::Raw);
    }
}
