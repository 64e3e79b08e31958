//! Seeded mutation tests of every reader of mlmap-datasets (see
//! `mlmap_core::testing::fuzz`): each reader gets valid inputs made here and a
//! few hundred deterministic mutants of them, and must read or refuse each one
//! with a message, never panic, hang or abort. `scripts/fuzz.sh` runs more.
//!
//! Readers that only take paths get each case written to a fresh folder:
//! a case left running by the hang detector must not see its file rewritten.

mod support;

use std::io::Cursor;
use std::path::{Path, PathBuf};

use mlmap_core::testing::fuzz::{CappedAlloc, Target};
use mlmap_core::Scan;
use mlmap_datasets::frame::read_rgb;
use mlmap_datasets::pointcloud2::{decode, parse_ros, parse_ros_pose};
use mlmap_datasets::rosbag::{BagOptions, RosBagSource};
use mlmap_datasets::{
    parse_pcd, write_pcd, LabelSet, PcdEncoding, ScanSource, SemanticKitti, SemanticKittiOptions, TartanAir,
    TartanAirOptions,
};
use support::bag_writer::BagWriter;
use support::ros_messages::{CloudMessage, PointField, FLOAT32, FLOAT64, UINT16};

// No small input justifies a gigabyte: such a request aborts here on every machine.
#[global_allocator]
static ALLOC: CappedAlloc = CappedAlloc::new(1 << 30);

fn target(reader: &str) -> Target {
    Target::new(reader).dirs(env!("CARGO_MANIFEST_DIR"), env!("CARGO_TARGET_TMPDIR"))
}

/// A fresh folder holding `files` (path relative to it, contents).
fn folder(files: &[(&str, &[u8])]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    for (name, bytes) in files {
        let path = dir.path().join(name);
        std::fs::create_dir_all(path.parent().expect("a file in the folder")).expect("create folder");
        std::fs::write(&path, bytes).expect("write case");
    }
    dir
}

fn text(bytes: &[u8]) -> Result<&str, String> {
    std::str::from_utf8(bytes).map_err(|e| format!("not UTF-8: {e}"))
}

fn le_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

// ---- PCD ----

fn sample_scan() -> Scan {
    let points: Vec<[f32; 3]> = (0..6).map(|i| [i as f32 * 0.5, 1.0 - i as f32, 0.25 * i as f32]).collect();
    let mut scan = Scan::in_map_frame(points, [0.5, -1.0, 1.5]);
    scan.labels = Some(vec![0, 1, 2, 3, 40, 252]);
    scan.fields.insert("intensity".into(), vec![0.1, 0.2, f32::NAN, 0.4, 0.5, 0.6]);
    scan
}

fn pcd_seeds() -> Vec<Vec<u8>> {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut seeds = Vec::new();
    for encoding in [PcdEncoding::Ascii, PcdEncoding::Binary, PcdEncoding::BinaryCompressed] {
        let path = dir.path().join(format!("{}.pcd", encoding.keyword()));
        write_pcd(&path, &sample_scan(), encoding).expect("write a seed");
        seeds.push(std::fs::read(&path).expect("read a seed"));
    }
    // What write_pcd never writes: v0.5 COLUMNS, a packed colour, a multi-element field, padding.
    seeds.push(
        b"VERSION .7\nFIELDS x y z rgb normal _\nSIZE 4 4 8 4 2 1\nTYPE F F F F I U\nCOUNT 1 1 1 1 3 1\n\
          WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3 4286611584 -1 0 1 0 9\n0.5 nan 1e3 1.5e-39 7 8 9 1\n"
            .to_vec(),
    );
    let mut binary = b"COLUMNS x y z label\nSIZE 4 4 4 2\nTYPE F F F U\nWIDTH 1\nHEIGHT 2\nDATA binary\n".to_vec();
    for (p, label) in [([1.0f32, 2.0, 3.0], 5u16), ([-1.0, 0.0, 8.0], 65535)] {
        binary.extend(le_bytes(&p));
        binary.extend_from_slice(&label.to_le_bytes());
    }
    seeds.push(binary);
    seeds
}

#[test]
fn pcd() {
    // Text mode too: the header's counts and sizes also get extreme numbers.
    let mut t = target("pcd").text();
    for seed in pcd_seeds() {
        t = t.seed(seed);
    }
    t.run(|bytes| parse_pcd(Path::new("fuzz.pcd"), bytes).map(drop).map_err(|e| e.to_string()));
}

// ---- KITTI ----

const POSE_LINE: &str = "1 0 0 0.5 0 1 0 -0.25 0 0 1 2\n";
const CALIB: &str = "P0: 7 0 6 0 0 7 1 0 0 0 1 0\nTr: 0 -1 0 0 0 0 -1 0 1 0 0 -0.1\n";

fn kitti_options(scans: usize) -> SemanticKittiOptions {
    SemanticKittiOptions { input_labels: None, ground_truth_labels: None, scan_num: Some(scans), ..Default::default() }
}

fn velodyne(points: usize) -> Vec<u8> {
    le_bytes(&(0..4 * points).map(|i| i as f32 * 0.25 - 3.0).collect::<Vec<_>>())
}

/// A sequence of one scan with these velodyne bytes, opened and read.
fn read_velodyne(bin: &[u8]) -> Result<(), String> {
    let dir =
        folder(&[("calib.txt", CALIB.as_bytes()), ("poses.txt", POSE_LINE.as_bytes()), ("velodyne/000000.bin", bin)]);
    let sequence = SemanticKitti::open(dir.path(), kitti_options(1)).map_err(|e| e.to_string())?;
    sequence.scan(0).map(drop).map_err(|e| e.to_string())
}

#[test]
fn kitti_velodyne() {
    let remission_nan = [velodyne(2), le_bytes(&[f32::NAN, f32::INFINITY, -0.0, 1.0])].concat();
    target("kitti-bin").seed(velodyne(5)).seed(remission_nan).run(read_velodyne);
}

#[test]
fn kitti_labels() {
    let labels = |ids: &[u32]| ids.iter().flat_map(|id| id.to_le_bytes()).collect::<Vec<u8>>();
    let with_instances = labels(&[40 | 7 << 16, 252, 0, 10 | 1 << 31]);
    target("kitti-label").seed(labels(&[0, 1, 10, 40])).seed(with_instances).run(|bytes| {
        let files: [(&str, &[u8]); 4] = [
            ("calib.txt", CALIB.as_bytes()),
            ("poses.txt", POSE_LINE.as_bytes()),
            ("velodyne/000000.bin", &velodyne(4)),
            ("labels/000000.label", bytes),
        ];
        let dir = folder(&files);
        let sequence = SemanticKitti::open(dir.path(), kitti_options(1)).map_err(|e| e.to_string())?;
        sequence.labels("labels", 0).map(drop).map_err(|e| e.to_string())
    });
}

/// A sequence of three scans with this `poses.txt` (or `calib.txt`), opened.
fn open_sequence(poses: &[u8], calib: &[u8]) -> Result<(), String> {
    let dir = folder(&[("calib.txt", calib), ("poses.txt", poses)]);
    SemanticKitti::open(dir.path(), kitti_options(3)).map(drop).map_err(|e| e.to_string())
}

#[test]
fn kitti_poses() {
    let three = POSE_LINE.repeat(3);
    let exotic = "1.0e0 0 0 -5e-1\t0 1 0 1e+3 0 0 1 0\r\n1 0 0 0 0 1 0 0 0 0 1 0\n  1 0 0 0 0 1 0 0 0 0 1 0  \n\n";
    target("kitti-poses").seed(three).seed(exotic).text().run(|bytes| open_sequence(bytes, CALIB.as_bytes()));
}

#[test]
fn kitti_calibration() {
    let tr_only = "Tr: 1 0 0 0 0 1 0 0 0 0 1 0";
    target("kitti-calib")
        .seed(CALIB)
        .seed(tr_only)
        .text()
        .run(|bytes| open_sequence(POSE_LINE.repeat(3).as_bytes(), bytes));
}

// ---- PointCloud2 and PoseStamped messages ----

fn cloud_seeds() -> Vec<Vec<u8>> {
    let points = [[1.0, 2.0, 3.0], [-4.0, 5.5, 0.25], [0.0, f32::NAN, 1e30]];
    let plain = CloudMessage::xyz_label("velodyne", 1_500_000_000, &points, &[1, 7, 300]);
    // Big endian, f64 z, a u16 label, point padding and row padding, two rows.
    let field = |name: &str, offset, datatype| PointField { name: name.into(), offset, datatype, count: 1 };
    let mut data = Vec::new();
    for row in 0..2u16 {
        for (i, p) in points.iter().enumerate() {
            data.extend_from_slice(&p[0].to_be_bytes());
            data.extend_from_slice(&p[1].to_be_bytes());
            data.extend_from_slice(&(p[2] as f64).to_be_bytes());
            data.extend_from_slice(&(row * 10 + i as u16).to_be_bytes());
            data.extend_from_slice(&[0xAA; 2]);
        }
        data.extend_from_slice(&[0; 3]);
    }
    let padded = CloudMessage {
        seq: 7,
        frame_id: "/map".into(),
        stamp_ns: 42,
        height: 2,
        width: 3,
        fields: vec![
            field("x", 0, FLOAT32),
            field("y", 4, FLOAT32),
            field("z", 8, FLOAT64),
            field("label", 16, UINT16),
        ],
        is_bigendian: true,
        point_step: 20,
        row_step: 63,
        data,
        is_dense: false,
    };
    // Class probabilities instead of a label, traversability and a kept scalar field.
    let mut probs = CloudMessage::xyz_label("base", 3, &points[..2], &[0, 0]);
    probs.fields.truncate(3);
    probs.fields.extend(
        ["prob_0", "prob_1", "traversability", "friction"].iter().zip(0..).map(|(n, k)| field(n, 12 + 4 * k, FLOAT32)),
    );
    probs.point_step = 28;
    probs.row_step = 56;
    probs.data = [[1.0, 2.0, 3.0, 0.2, 0.8, 1.0, 0.5], [4.0, 5.0, 6.0, 0.9, 0.1, 0.0, 0.7]]
        .iter()
        .flat_map(|p| le_bytes(p))
        .collect();
    let empty = CloudMessage::xyz_label("velodyne", 0, &[], &[]);
    vec![plain.to_ros(), padded.to_ros(), probs.to_ros(), empty.to_ros()]
}

#[test]
fn pointcloud2() {
    let mut t = target("pointcloud2");
    for seed in cloud_seeds() {
        t = t.seed(seed);
    }
    t.run(|bytes| {
        let cloud = parse_ros(bytes)?;
        decode(&cloud.view(), &["friction".to_string()]).map(drop).map_err(|e| e.to_string())
    });
}

#[test]
fn pose_stamped() {
    let pose = support::ros_messages::pose_stamped("map", 1_000_000_001, [1.0, -2.0, 0.5], [0.0, 0.0, 0.6, 0.8]);
    let odd = support::ros_messages::pose_stamped("", u64::from(u32::MAX) * 1_000_000_000, [f64::NAN; 3], [0.0; 4]);
    target("ros-pose").seed(pose).seed(odd).run(|bytes| parse_ros_pose(bytes).map(drop));
}

// ---- TartanAir: .npy depth and labels, PNG images ----

/// A version 1.0 `.npy` file (version 2.0 with `wide_header`) of a C-order 2-D array.
fn npy(descr: &str, shape: (usize, usize), data: &[u8], wide_header: bool) -> Vec<u8> {
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': ({}, {}), }}", shape.0, shape.1);
    let prefix = if wide_header { 12 } else { 10 };
    while (prefix + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = b"\x93NUMPY".to_vec();
    if wide_header {
        out.extend_from_slice(&[2, 0]);
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    } else {
        out.extend_from_slice(&[1, 0]);
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    }
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(data);
    out
}

const TARTAN_POSE: &str = "0 0 0 0 0 0 1\n";
const DEPTH_NPY: &str = "depth_left/000000_left_depth.npy";

fn depth_2x3() -> Vec<u8> {
    npy("<f4", (2, 3), &le_bytes(&[1.0, 2.5, 0.0, -1.0, f32::NAN, 39.0]), false)
}

#[test]
fn npy_depth() {
    let f8: Vec<u8> = [0.5f64, 1e300, 3.0, 4.0, 5.0, 6.0].iter().flat_map(|v| v.to_le_bytes()).collect();
    // Text mode: the header's shape also gets extreme numbers.
    target("npy-depth").text().seed(depth_2x3()).seed(npy("<f8", (3, 2), &f8, true)).run(|bytes| {
        let dir = folder(&[("pose_left.txt", TARTAN_POSE.as_bytes()), (DEPTH_NPY, bytes)]);
        let trajectory = TartanAir::open(dir.path(), TartanAirOptions::default()).map_err(|e| e.to_string())?;
        trajectory.scan(0).map(drop).map_err(|e| e.to_string())
    });
}

#[test]
fn npy_labels() {
    let wide =
        |values: &[i64], size: usize| values.iter().flat_map(|v| v.to_le_bytes()[..size].to_vec()).collect::<Vec<u8>>();
    let ids = [0, 1, 2, 3, 254, 255];
    let mut t = target("npy-labels").text();
    for (descr, size) in [("|u1", 1), ("<u2", 2), ("<u4", 4), ("<i4", 4), ("<i8", 8)] {
        t = t.seed(npy(descr, (2, 3), &wide(&ids, size), false));
    }
    t.run(|bytes| {
        let depth = depth_2x3();
        let dir = folder(&[
            ("pose_left.txt", TARTAN_POSE.as_bytes()),
            (DEPTH_NPY, &depth),
            ("seg_left/000000_left.npy", bytes),
        ]);
        let options = TartanAirOptions { semantic_folder: Some("seg_left".into()), ..Default::default() };
        let trajectory = TartanAir::open(dir.path(), options).map_err(|e| e.to_string())?;
        trajectory.scan(0).map(drop).map_err(|e| e.to_string())
    });
}

fn png(image: image::DynamicImage) -> Vec<u8> {
    let mut bytes = Cursor::new(Vec::new());
    image.write_to(&mut bytes, image::ImageFormat::Png).expect("encode a PNG");
    bytes.into_inner()
}

#[test]
fn png_rgb() {
    let rgb = image::RgbImage::from_fn(4, 3, |x, y| image::Rgb([x as u8 * 60, y as u8 * 80, 7]));
    let rgba = image::RgbaImage::from_fn(2, 2, |x, y| image::Rgba([x as u8, y as u8, 200, 128]));
    let grey = image::GrayImage::from_fn(3, 1, |x, _| image::Luma([x as u8 * 100]));
    target("png").seed(png(rgb.into())).seed(png(rgba.into())).seed(png(grey.into())).run(|bytes| {
        let dir = folder(&[("image.png", bytes)]);
        read_rgb(&dir.path().join("image.png")).map(drop).map_err(|e| e.to_string())
    });
}

#[test]
fn png_depth() {
    let depth = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_fn(3, 2, |x, y| {
        image::Luma([(x * 900 + y * 40) as u16])
    });
    let wrong_depth_is_refused = png(image::GrayImage::new(1, 1).into());
    let poses = TARTAN_POSE.repeat(3);
    let read = move |bytes: &[u8]| {
        let dir = folder(&[("pose_left.txt", poses.as_bytes()), ("depth_left/000002_left_depth.png", bytes)]);
        let trajectory = TartanAir::open(dir.path(), TartanAirOptions::original()).map_err(|e| e.to_string())?;
        trajectory.scan(0).map(drop).map_err(|e| e.to_string())
    };
    assert!(read(&wrong_depth_is_refused).unwrap_err().contains("16-bit"), "an 8-bit depth PNG is refused");
    target("png-depth").seed(png(depth.into())).run(read);
}

// ---- Label sets ----

#[test]
fn label_set_yaml() {
    let mut t = target("labels-yaml").text();
    for name in LabelSet::builtin_names() {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../config/labels/{name}.yaml"));
        t = t.seed(std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())));
    }
    t.run(|bytes| LabelSet::from_yaml(Path::new("fuzz.yaml"), text(bytes)?).map(drop).map_err(|e| e.to_string()));
}

// ---- ROS bags ----

const SECOND: u64 = 1_000_000_000;

fn bag_points(k: usize) -> Vec<[f32; 3]> {
    (0..4).map(|i| [i as f32, k as f32, 0.5]).collect()
}

/// Two clouds with their poses: in the poses' frame (`map`) or in the sensor's.
fn sample_bag(cloud_frame: &str) -> BagWriter {
    let mut bag = BagWriter::new();
    for k in 0..2 {
        let stamp = (10 + k as u64) * SECOND;
        let cloud = CloudMessage::xyz_label(cloud_frame, stamp, &bag_points(k), &[1, 2, 3, 4]);
        bag = bag.pose("/pose", "map", stamp, [k as f64, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0]).cloud("/points", &cloud);
    }
    bag
}

/// Opens the bag and reads every scan; the first error, if any, after all were read.
fn read_bag(path: &Path) -> Result<(), String> {
    let source = RosBagSource::open(path, BagOptions::default()).map_err(|e| e.to_string())?;
    let scans: Vec<_> = (0..source.len()).map(|i| source.scan(i)).collect();
    scans.into_iter().try_for_each(|scan| scan.map(drop)).map_err(|e| e.to_string())
}

#[test]
fn bag_writer_output_opens_and_gives_back_the_points() {
    let dir = tempfile::tempdir().unwrap();
    for (name, bag) in
        [("one_chunk", sample_bag("map")), ("chunk_per_message", sample_bag("velodyne").chunk_per_message())]
    {
        let path = dir.path().join(format!("{name}.bag"));
        bag.write(&path).unwrap();
        assert_eq!(std::fs::read(&path).unwrap()[..13], *b"#ROSBAG V2.0\n");
        let source = RosBagSource::open(&path, BagOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(source.len(), 2, "{name}");
        for k in 0..2 {
            let scan = source.scan(k).unwrap_or_else(|e| panic!("{name} scan {k}: {e}"));
            assert_eq!(scan.points, bag_points(k), "{name} scan {k}");
            assert_eq!(scan.labels, Some(vec![1, 2, 3, 4]), "{name} scan {k}");
            assert_eq!(scan.origin, [k as f64, 0.0, 1.0], "{name} scan {k}: the pose at the cloud's stamp");
            assert_eq!(
                scan.to_map.is_identity(),
                name == "one_chunk",
                "{name}: only a cloud in `map` is left as it is"
            );
        }
    }
}

#[test]
fn rosbag() {
    // Unpadded headers keep most mutations off the 4 KiB of bag header padding.
    target("rosbag")
        .seed(sample_bag("map").finish())
        .seed(sample_bag("velodyne").chunk_per_message().unpadded_header().finish())
        .seed(sample_bag("map").messages_per_chunk(3).unpadded_header().finish())
        .run(|bytes| {
            let dir = folder(&[("fuzz.bag", bytes)]);
            read_bag(&dir.path().join("fuzz.bag"))
        });
}
