//! SemanticKITTI reader tests: the shared sequence 08 and small hand-made sequences.

use std::path::{Path, PathBuf};

use super::*;
use crate::test_data::{assert_names_file, shared_data};

fn sequence_08() -> Option<PathBuf> {
    shared_data().map(|data| data.join("semantickitti/sequences/08"))
}

/// Line `line` (0-based) of a KITTI text file as a transform, parsed here independently of the reader.
fn transform_from_line(path: &Path, line: usize, prefix: &str) -> Transform {
    let text = std::fs::read_to_string(path).expect("reads");
    let line = text.lines().filter(|l| l.starts_with(prefix)).nth(line).expect("line exists");
    let values: Vec<f64> = line[prefix.len()..].split_whitespace().map(|t| t.parse().expect("number")).collect();
    Transform::from_row_major(&values.try_into().expect("12 values"))
}

#[test]
fn sequence_08_scan_0_has_its_points_pose_and_labels() {
    let Some(dir) = sequence_08() else { return };
    let kitti = SemanticKitti::open(&dir, SemanticKittiOptions::default()).expect("opens");
    assert_eq!(kitti.len(), 10);

    let scan = kitti.scan(0).expect("scan 0 reads");
    assert_eq!(scan.len(), 123_389);
    let pose_0 = transform_from_line(&dir.join("poses.txt"), 0, "");
    let tr = transform_from_line(&dir.join("calib.txt"), 0, "Tr:");
    assert_eq!(kitti.velodyne_to_camera(), tr);
    assert_eq!(scan.to_map, pose_0.compose(&tr));
    assert_eq!(scan.origin, scan.to_map.translation());
    assert_eq!(scan.fields.get("remission").map(Vec::len), Some(123_389));

    let predictions = scan.labels.as_ref().expect("input labels from predictions/");
    assert_eq!(predictions.len(), scan.len());
    let truth = kitti.ground_truth(0).expect("ground truth reads");
    assert_eq!(truth.len(), scan.len());
    assert!(predictions.iter().chain(&truth).all(|&c| c < 20));
    assert!(predictions.iter().all(|&c| c != 0), "the network never predicts raw id 0");
    // Roughly 80 % point accuracy is what the shared predictions are documented to reach.
    let agree = predictions.iter().zip(&truth).filter(|(p, t)| p == t).count() as f64 / truth.len() as f64;
    assert!(agree > 0.6, "predictions agree with ground truth on {agree:.2} of points");
}

#[test]
fn sequence_08_point_and_moving_object_counts_match_the_reference() {
    let Some(dir) = sequence_08() else { return };
    let kitti = SemanticKitti::open(&dir, SemanticKittiOptions::default()).expect("opens");
    let mut total = 0;
    let (mut moving_car, mut moving_person) = (0, 0);
    for i in 0..kitti.len() {
        let size = std::fs::metadata(kitti.velodyne_path(i)).expect("velodyne file").len();
        let points = velodyne_point_count(&kitti.velodyne_path(i), size).expect("whole records");
        assert!((122_792..=123_445).contains(&points), "scan {i}: {points} points");
        total += points;
        let raw = read_raw_labels(&kitti.label_path("labels", i), points).expect("ground truth");
        moving_car += raw.iter().filter(|&&id| id == 252).count();
        moving_person += raw.iter().filter(|&&id| id == 254).count();
    }
    assert_eq!(total, 1_231_628);
    assert_eq!((moving_car, moving_person), (13_192, 1_734));
}

#[test]
fn scan_num_limits_the_range_and_out_of_range_is_an_error() {
    let Some(dir) = sequence_08() else { return };
    let options = SemanticKittiOptions { scan_num: Some(3), ..Default::default() };
    let kitti = SemanticKitti::open(&dir, options).expect("opens");
    assert_eq!(kitti.len(), 3);
    let err = kitti.scan(3).expect_err("scan 3 is outside 0..3");
    assert!(matches!(err, DatasetError::ScanIndex { index: 3, len: 3, .. }), "{err}");
    assert_names_file(&err, &dir);

    let too_many = SemanticKittiOptions { scan_num: Some(11), ..Default::default() };
    let err = SemanticKitti::open(&dir, too_many).expect_err("poses.txt has 10 lines");
    assert!(matches!(err, DatasetError::MissingPose { scan: 10, line: 11, .. }), "{err}");
    assert_names_file(&err, &dir.join("poses.txt"));
}

/// A two-scan sequence in a temporary folder: a translation-only pose per scan,
/// `Tr` a quarter turn about z.
struct Fixture {
    dir: tempfile::TempDir,
}

impl Fixture {
    const POSES: &'static str = "1 0 0 10 0 1 0 20 0 0 1 30\n1 0 0 11 0 1 0 20 0 0 1 30\n";
    const CALIB: &'static str = "P0: 1 0 0 0 0 1 0 0 0 0 1 0\nTr: 0 -1 0 0 1 0 0 0 0 0 1 0.5\n";

    fn new() -> Fixture {
        let fixture = Fixture { dir: tempfile::tempdir().expect("temp dir") };
        for sub in ["velodyne", "labels", "predictions"] {
            std::fs::create_dir(fixture.path().join(sub)).expect("create folder");
        }
        for i in 0..2 {
            fixture.write(&format!("velodyne/{i:06}.bin"), &velodyne(&[[1.0, 0.0, 0.0, 0.3], [0.0, 2.0, 0.0, 0.6]]));
            fixture.write(&format!("labels/{i:06}.label"), &labels(&[(5 << 16) | 40, 60]));
            fixture.write(&format!("predictions/{i:06}.label"), &labels(&[252, 9999]));
        }
        fixture.write("poses.txt", Self::POSES.as_bytes());
        fixture.write("calib.txt", Self::CALIB.as_bytes());
        fixture
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    fn write(&self, name: &str, bytes: &[u8]) {
        std::fs::write(self.path().join(name), bytes).expect("write fixture");
    }

    fn open(&self) -> Result<SemanticKitti, DatasetError> {
        SemanticKitti::open(self.path(), SemanticKittiOptions::default())
    }
}

fn velodyne(records: &[[f32; 4]]) -> Vec<u8> {
    records.iter().flatten().flat_map(|v| v.to_le_bytes()).collect()
}

fn labels(values: &[u32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

#[test]
fn hand_made_sequence_composes_pose_and_calibration() {
    let fixture = Fixture::new();
    let kitti = fixture.open().expect("opens");
    assert_eq!(kitti.len(), 2);
    let scan = kitti.scan(1).expect("scan 1");
    assert_eq!(scan.points, vec![[1.0, 0.0, 0.0], [0.0, 2.0, 0.0]]);
    assert_eq!(scan.origin, [11.0, 20.0, 30.5]);
    // Tr turns velodyne x into camera y, then the pose translates.
    assert_eq!(scan.map_points(), vec![[11.0, 21.0, 30.5], [9.0, 20.0, 30.5]]);
    assert_eq!(scan.labels, Some(vec![1, 0]), "moving-car 252 → car, unknown 9999 → 0");
    assert_eq!(kitti.ground_truth(1).ok(), Some(vec![9, 9]), "road 40 with instance bits, lane-marking 60");
    assert_eq!(scan.fields["remission"], vec![0.3, 0.6]);
}

#[test]
fn an_evaluation_map_changes_the_ground_truth_only() {
    let fixture = Fixture::new();
    let original = LabelSet::semantickitti().for_evaluation("original").expect("built-in evaluation map");
    let options = SemanticKittiOptions { ground_truth_label_set: Some(original), ..Default::default() };
    let kitti = SemanticKitti::open(fixture.path(), options).expect("opens");
    assert_eq!(kitti.ground_truth(1).ok(), Some(vec![9, 0]), "road stays road, lane-marking is unlabelled");
    assert_eq!(kitti.scan(1).expect("scan 1").labels, Some(vec![1, 0]), "the input labels keep the learning map");
    let e = LabelSet::semantickitti().for_evaluation("nope").unwrap_err();
    assert!(e.contains("nope") && e.contains("original"), "{e}");
}

#[test]
fn without_label_folders_scans_have_no_labels() {
    let fixture = Fixture::new();
    let options = SemanticKittiOptions { input_labels: None, ground_truth_labels: None, ..Default::default() };
    let kitti = SemanticKitti::open(fixture.path(), options).expect("opens");
    assert!(kitti.scan(0).expect("scan 0").labels.is_none());
    let err = kitti.ground_truth(0).expect_err("no ground truth configured");
    assert_names_file(&err, fixture.path());
}

#[test]
fn malformed_sequences_give_errors_that_name_the_file() {
    let fixture = Fixture::new();
    let bin = fixture.path().join("velodyne/000001.bin");
    fixture.write("velodyne/000001.bin", &[0; 40]);
    let err = fixture.open().expect("opens").scan(1).expect_err("40-byte scan");
    assert!(matches!(err, DatasetError::SizeNotMultiple { size: 40, record: 16, .. }), "{err}");
    assert_names_file(&err, &bin);

    let fixture = Fixture::new();
    let label = fixture.path().join("predictions/000000.label");
    fixture.write("predictions/000000.label", &labels(&[1, 2, 3]));
    let err = fixture.open().expect("opens").scan(0).expect_err("3 labels for 2 points");
    assert!(matches!(err, DatasetError::LabelCount { labels: 3, points: 2, .. }), "{err}");
    assert_names_file(&err, &label);

    let fixture = Fixture::new();
    fixture.write("poses.txt", Fixture::POSES.lines().next().unwrap_or_default().as_bytes());
    let err = fixture.open().expect_err("one pose for two scans");
    assert!(matches!(err, DatasetError::MissingPose { scan: 1, line: 2, .. }), "{err}");
    assert_names_file(&err, &fixture.path().join("poses.txt"));

    let fixture = Fixture::new();
    fixture.write("calib.txt", b"\x7fELF garbage \n\n Tr 1 2 3");
    let err = fixture.open().expect_err("garbage calibration");
    assert_names_file(&err, &fixture.path().join("calib.txt"));

    let fixture = Fixture::new();
    fixture.write("calib.txt", b"");
    let err = fixture.open().expect_err("empty calibration");
    assert!(matches!(err, DatasetError::EmptyFile { .. }), "{err}");

    let fixture = Fixture::new();
    std::fs::remove_file(fixture.path().join("velodyne/000001.bin")).expect("remove");
    let options = SemanticKittiOptions { scan_num: Some(2), ..Default::default() };
    let kitti = SemanticKitti::open(fixture.path(), options).expect("opens");
    let err = kitti.scan(1).expect_err("missing velodyne file");
    assert!(matches!(err, DatasetError::Io { .. }), "{err}");
    assert_names_file(&err, &fixture.path().join("velodyne/000001.bin"));
    let err = kitti.ground_truth(1).expect_err("ground truth needs the point count");
    assert_names_file(&err, &fixture.path().join("velodyne/000001.bin"));

    let fixture = Fixture::new();
    std::fs::remove_file(fixture.path().join("labels/000000.label")).expect("remove");
    let err = fixture.open().expect("opens").ground_truth(0).expect_err("missing label file");
    assert_names_file(&err, &fixture.path().join("labels/000000.label"));

    let missing = fixture.path().join("no_such_sequence");
    let err = SemanticKitti::open(&missing, SemanticKittiOptions::default()).expect_err("no folder");
    assert_names_file(&err, &missing.join("velodyne"));
}
