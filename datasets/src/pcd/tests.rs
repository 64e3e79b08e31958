//! PCD reader tests: the shared LA3DM scans, round trips through the writer,
//! hand-made files of every encoding, and malformed files.

use mlmap_core::TRAVERSABILITY;
use std::path::{Path, PathBuf};

use super::*;
use crate::test_data::{assert_names_file, shared_data};

fn write_file(dir: &tempfile::TempDir, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.path().join(name);
    std::fs::write(&path, bytes).expect("write fixture");
    path
}

fn header(fields: &str, size: &str, kind: &str, points: usize, data: &str) -> String {
    let count = vec!["1"; fields.split_whitespace().count()].join(" ");
    format!(
        "# .PCD v0.7\nVERSION 0.7\nFIELDS {fields}\nSIZE {size}\nTYPE {kind}\nCOUNT {count}\nWIDTH {points}\n\
         HEIGHT 1\nVIEWPOINT 0.5 -1 2 1 0 0 0\nPOINTS {points}\nDATA {data}\n"
    )
}

fn same_f32(a: &[f32], b: &[f32]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}

fn assert_same_scan(a: &Scan, b: &Scan) {
    let flat = |s: &Scan| s.points.iter().flatten().copied().collect::<Vec<f32>>();
    assert!(same_f32(&flat(a), &flat(b)), "points differ");
    assert_eq!(a.origin, b.origin);
    assert_eq!(a.labels, b.labels);
    match (a.field(TRAVERSABILITY), b.field(TRAVERSABILITY)) {
        (Some(x), Some(y)) => assert!(same_f32(x, y), "traversability differs"),
        (x, y) => assert_eq!(x.is_some(), y.is_some()),
    }
    assert_eq!(a.fields.keys().collect::<Vec<_>>(), b.fields.keys().collect::<Vec<_>>());
    for (name, values) in &a.fields {
        assert!(same_f32(values, &b.fields[name]), "field {name} differs");
    }
}

fn sample_scan() -> Scan {
    let points = vec![[1.0, -2.5, 3.25], [f32::NAN, f32::NAN, f32::NAN], [1e-7, 123456.79, -0.1], [0.0, 0.0, 0.0]];
    let mut scan = Scan::in_map_frame(points, [0.999984, 1.00002, 0.0997671]);
    scan.labels = Some(vec![3, 0, 4_000_000_000, 1]);
    scan.set_field(TRAVERSABILITY, Some(vec![0.0, 1.0, 0.25, f32::NAN]));
    scan.fields.insert("intensity".into(), vec![0.5, 10.0, -1.0, 7.0]);
    scan.fields.insert("friction".into(), vec![0.1, 0.2, 0.3, 0.4]);
    scan
}

#[test]
fn annotated_toy_scans_use_declared_fields_and_ignore_the_extra_column() {
    let Some(data) = shared_data() else { return };
    let dir = data.join("la3dm-sim/sim_unstructured_annotated");
    for i in 1..=12 {
        let path = dir.join(format!("sim_unstructured_annotated_{i}.pcd"));
        let scan = read_pcd(&path).expect("annotated scan reads");
        let header = read_pcd_header(&path).expect("header reads");
        assert!((3203..=3500).contains(&scan.len()), "{}: {} points", path.display(), scan.len());
        assert_eq!(scan.len(), header.points);
        let labels = scan.labels.as_ref().expect("label field");
        assert_eq!(labels.len(), scan.len());
        assert!(labels.iter().all(|l| (1..=3).contains(l)), "{}: label outside 1..=3", path.display());
        assert_eq!(scan.origin, header.origin());
        assert!(scan.to_map.is_identity());
        assert!(scan.fields.is_empty(), "the undeclared column must not become a field");
    }
    let first = read_pcd(dir.join("sim_unstructured_annotated_1.pcd")).expect("first scan reads");
    assert_eq!(first.origin, [0.999984, 1.00002, 0.0997671]);
    assert_eq!(first.points[0], [1.3917038, 1.4300275, 0.19733357]);
    assert_eq!(first.labels.as_ref().map(|l| l[0]), Some(3));
}

#[test]
fn binary_sim_scan_has_3500_points_and_intensity() {
    let Some(data) = shared_data() else { return };
    let path = data.join("la3dm-sim/sim_structured/sim_structured_1.pcd");
    let header = read_pcd_header(&path).expect("header reads");
    assert_eq!(header.encoding, PcdEncoding::Binary);
    let scan = read_pcd(&path).expect("binary scan reads");
    assert_eq!(scan.len(), 3500);
    assert_eq!(scan.fields.get("intensity").map(Vec::len), Some(3500));
    assert_eq!(scan.origin, [0.999982, 1.00002, 0.0997627]);
    assert!(scan.labels.is_none());
}

#[test]
fn real_scan_round_trips_through_binary_compressed() {
    let Some(data) = shared_data() else { return };
    let original = read_pcd(data.join("la3dm-sim/sim_structured/sim_structured_1.pcd")).expect("reads");
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("compressed.pcd");
    write_pcd(&path, &original, PcdEncoding::BinaryCompressed).expect("writes");
    let header = read_pcd_header(&path).expect("header reads");
    assert_eq!(header.encoding, PcdEncoding::BinaryCompressed);
    assert_same_scan(&original, &read_pcd(&path).expect("compressed reads"));
}

#[test]
fn every_encoding_round_trips_labels_traversability_fields_and_nan() {
    let scan = sample_scan();
    let dir = tempfile::tempdir().expect("temp dir");
    for encoding in [PcdEncoding::Ascii, PcdEncoding::Binary, PcdEncoding::BinaryCompressed] {
        let path = dir.path().join(format!("{}.pcd", encoding.keyword()));
        write_pcd(&path, &scan, encoding).expect("writes");
        let back = read_pcd(&path).expect("reads back");
        assert_eq!(read_pcd_header(&path).map(|h| h.encoding).ok(), Some(encoding));
        assert_same_scan(&scan, &back);
    }
}

#[test]
fn empty_scan_round_trips() {
    let scan = Scan::in_map_frame(Vec::new(), [1.0, 2.0, 3.0]);
    let dir = tempfile::tempdir().expect("temp dir");
    for encoding in [PcdEncoding::Ascii, PcdEncoding::Binary, PcdEncoding::BinaryCompressed] {
        let path = dir.path().join(format!("{}.pcd", encoding.keyword()));
        write_pcd(&path, &scan, encoding).expect("writes");
        let back = read_pcd(&path).expect("reads back");
        assert!(back.is_empty());
        assert_eq!(back.origin, [1.0, 2.0, 3.0]);
    }
}

#[test]
fn writer_puts_points_in_the_map_frame() {
    let to_map = mlmap_core::Transform::from_translation([10.0, 0.0, -1.0]);
    let scan = Scan::in_sensor_frame(vec![[1.0, 2.0, 3.0]], to_map);
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("moved.pcd");
    write_pcd(&path, &scan, PcdEncoding::Binary).expect("writes");
    let back = read_pcd(&path).expect("reads back");
    assert_eq!(back.points, vec![[11.0, 2.0, 2.0]]);
    assert_eq!(back.origin, [10.0, 0.0, -1.0]);
}

#[test]
fn writer_refuses_bad_channels_and_names() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("bad.pcd");
    let mut short = sample_scan();
    short.fields.insert("intensity".into(), vec![1.0]);
    let err = write_pcd(&path, &short, PcdEncoding::Ascii).expect_err("short channel");
    assert!(matches!(err, DatasetError::Unwritable { .. }), "{err}");
    assert_names_file(&err, &path);
    let mut spaced = sample_scan();
    spaced.fields.insert("two words".into(), vec![0.0; 4]);
    assert!(write_pcd(&path, &spaced, PcdEncoding::Binary).is_err());
}

/// A binary_compressed file built by hand with a known LZF stream: the point
/// data is column-major ("structure of arrays"), so x x y y z z for two points.
#[test]
fn hand_made_binary_compressed_is_read_column_major() {
    let mut lzf = Vec::new();
    for value in [1.0f32, 2.0, 3.0] {
        lzf.push(0x03); // literal run of 4 bytes
        lzf.extend_from_slice(&value.to_le_bytes());
        lzf.extend_from_slice(&[0x40, 0x03]); // back-reference: length 4, distance 4
    }
    let mut file = header("x y z", "4 4 4", "F F F", 2, "binary_compressed").into_bytes();
    file.extend_from_slice(&(lzf.len() as u32).to_le_bytes());
    file.extend_from_slice(&24u32.to_le_bytes());
    file.extend_from_slice(&lzf);
    let dir = tempfile::tempdir().expect("temp dir");
    let path = write_file(&dir, "hand.pcd", &file);
    let scan = read_pcd(&path).expect("reads");
    assert_eq!(scan.points, vec![[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]]);
    assert_eq!(scan.origin, [0.5, -1.0, 2.0]);
}

#[test]
fn every_numeric_type_is_read_in_binary() {
    let mut file = header(
        "x y z label u8 u16 i8 i16 i32 f64 u64 i64",
        "4 4 4 4 1 2 1 2 4 8 8 8",
        "F F F U U U I I I F U I",
        1,
        "binary",
    )
    .into_bytes();
    for v in [1.5f32, -2.0, 3.0] {
        file.extend_from_slice(&v.to_le_bytes());
    }
    file.extend_from_slice(&7u32.to_le_bytes());
    file.push(250);
    file.extend_from_slice(&65000u16.to_le_bytes());
    file.push((-3i8) as u8);
    file.extend_from_slice(&(-1000i16).to_le_bytes());
    file.extend_from_slice(&(-100000i32).to_le_bytes());
    file.extend_from_slice(&0.125f64.to_le_bytes());
    file.extend_from_slice(&9u64.to_le_bytes());
    file.extend_from_slice(&(-9i64).to_le_bytes());
    let dir = tempfile::tempdir().expect("temp dir");
    let scan = read_pcd(write_file(&dir, "types.pcd", &file)).expect("reads");
    assert_eq!(scan.points, vec![[1.5, -2.0, 3.0]]);
    assert_eq!(scan.labels, Some(vec![7]));
    let field = |name: &str| scan.fields[name][0];
    assert_eq!(
        [field("u8"), field("u16"), field("i8"), field("i16"), field("i32"), field("f64"), field("u64"), field("i64")],
        [250.0, 65000.0, -3.0, -1000.0, -100000.0, 0.125, 9.0, -9.0]
    );
}

#[test]
fn ascii_traversability_rgb_padding_and_multi_element_fields() {
    let text = "VERSION 0.7\nFIELDS x y z traversability rgb _ normal\nSIZE 4 4 4 4 4 1 4\n\
                TYPE F F F F F U F\nCOUNT 1 1 1 1 1 1 3\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n\
                1 2 3 0.75 16744512 0 0.1 0.2 0.3\n";
    let dir = tempfile::tempdir().expect("temp dir");
    let scan = read_pcd(write_file(&dir, "rich.pcd", text.as_bytes())).expect("reads");
    assert_eq!(scan.field(TRAVERSABILITY), Some(&vec![0.75]));
    assert_eq!((scan.fields["r"][0], scan.fields["g"][0], scan.fields["b"][0]), (255.0, 128.0, 64.0));
    assert_eq!(scan.fields["normal_2"], vec![0.3]);
    assert!(!scan.fields.contains_key("_") && !scan.fields.contains_key("rgb"));
    assert_eq!(scan.origin, [0.0, 0.0, 0.0]);
}

#[test]
fn ascii_nan_points_are_kept() {
    let text = header("x y z", "4 4 4", "F F F", 2, "ascii") + "nan nan nan\n1 2 3\n";
    let dir = tempfile::tempdir().expect("temp dir");
    let scan = read_pcd(write_file(&dir, "nan.pcd", text.as_bytes())).expect("reads");
    assert_eq!(scan.len(), 2);
    assert!(scan.points[0].iter().all(|v| v.is_nan()));
}

/// Reads `bytes` as a PCD file and returns the error, checking it names the file.
fn read_error(name: &str, bytes: &[u8]) -> DatasetError {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = write_file(&dir, name, bytes);
    let err = read_pcd(&path).expect_err("malformed file must not read");
    assert_names_file(&err, &path);
    err
}

#[test]
fn malformed_files_give_errors_that_name_them() {
    let ascii = header("x y z label", "4 4 4 4", "F F F U", 2, "ascii");

    let err = read_error("empty.pcd", b"");
    assert!(matches!(err, DatasetError::EmptyFile { .. }), "{err}");

    let no_fields = ascii.replace("FIELDS x y z label\n", "") + "1 2 3 1\n1 2 3 1\n";
    let err = read_error("no_fields.pcd", no_fields.as_bytes());
    assert!(matches!(err, DatasetError::MissingHeaderField { keyword: "FIELDS", .. }), "{err}");

    let zipped = ascii.replace("DATA ascii", "DATA zipped");
    let err = read_error("zipped.pcd", zipped.as_bytes());
    assert!(err.to_string().contains("zipped.pcd:11: unknown DATA kind `zipped`"), "{err}");

    let err = read_error("short_row.pcd", (ascii.clone() + "1 2 3 1\n1 2 3\n").as_bytes());
    assert!(matches!(err, DatasetError::TokenCount { line: 13, expected: 4, found: 3, .. }), "{err}");

    let err = read_error("word.pcd", (ascii.clone() + "1 2 3 1\n1 two 3 1\n").as_bytes());
    assert!(matches!(&err, DatasetError::NotANumber { line: 13, token, .. } if token == "two"), "{err}");

    let err = read_error("few_rows.pcd", (ascii.clone() + "1 2 3 1\n").as_bytes());
    assert!(matches!(err, DatasetError::MissingRows { expected: 2, found: 1, .. }), "{err}");

    let err = read_error("negative.pcd", (ascii.clone() + "1 2 3 1\n1 2 3 -1\n").as_bytes());
    assert!(matches!(err, DatasetError::BadLabel { point: 1, .. }), "{err}");

    let err = read_error("fraction.pcd", (ascii.clone() + "1 2 3 1.5\n1 2 3 1\n").as_bytes());
    assert!(matches!(err, DatasetError::BadLabel { point: 0, .. }), "{err}");
}

#[test]
fn truncated_binary_reports_expected_and_actual_bytes() {
    let mut file = header("x y z", "4 4 4", "F F F", 3, "binary").into_bytes();
    let header_len = file.len() as u64;
    file.extend_from_slice(&[0; 20]);
    let err = read_error("truncated.pcd", &file);
    match err {
        DatasetError::Truncated { expected, actual, .. } => {
            assert_eq!((expected, actual), (header_len + 36, header_len + 20));
        }
        other => panic!("expected Truncated, got {other}"),
    }
}

#[test]
fn truncated_real_binary_scan_is_an_error() {
    let Some(data) = shared_data() else { return };
    let path = data.join("la3dm-sim/sim_structured/sim_structured_1.pcd");
    let bytes = std::fs::read(&path).expect("reads");
    // PCL pads its binary files to whole pages; the point data ends well before the file does.
    let data_end = read_pcd_header(&path).expect("header").data_offset + 3500 * 16;
    assert!(data_end < bytes.len());
    let err = read_error("cut.pcd", &bytes[..data_end - 100]);
    match err {
        DatasetError::Truncated { expected, actual, .. } => {
            assert_eq!((expected, actual), (data_end as u64, data_end as u64 - 100));
        }
        other => panic!("expected Truncated, got {other}"),
    }
}

#[test]
fn corrupt_binary_compressed_is_an_error() {
    let good = write::encode_pcd(&sample_scan(), PcdEncoding::BinaryCompressed).expect("encodes");
    let marker = b"DATA binary_compressed\n";
    let data_start = good.windows(marker.len()).position(|w| w == marker).map(|i| i + marker.len()).expect("DATA line");

    // The stored sizes promise more compressed bytes than the file holds.
    let err = read_error("cut_compressed.pcd", &good[..good.len() - 3]);
    assert!(matches!(err, DatasetError::Truncated { .. }), "{err}");

    // Only part of the size words.
    let err = read_error("no_sizes.pcd", &good[..data_start + 5]);
    assert!(matches!(err, DatasetError::Truncated { .. }), "{err}");

    // An uncompressed size that does not match the header.
    let mut wrong_size = good.clone();
    wrong_size[data_start + 4] ^= 0x01;
    let err = read_error("wrong_size.pcd", &wrong_size);
    assert!(matches!(err, DatasetError::Decompression { .. }), "{err}");

    // Sizes that no LZF stream of that length can reach are refused before allocating.
    let mut huge = header("x y z", "4 4 4", "F F F", 100_000_000, "binary_compressed").into_bytes();
    huge.extend_from_slice(&4u32.to_le_bytes());
    huge.extend_from_slice(&1_200_000_000u32.to_le_bytes());
    huge.extend_from_slice(&[0x40, 0x03, 0x40, 0x03]);
    let err = read_error("huge.pcd", &huge);
    assert!(matches!(err, DatasetError::Decompression { .. }), "{err}");

    // A back-reference before the start of the output.
    let mut bad_stream = good.clone();
    bad_stream[data_start + 8] = 0x40;
    let err = read_error("bad_stream.pcd", &bad_stream);
    assert!(matches!(err, DatasetError::Decompression { .. }), "{err}");
}

#[test]
fn path_in_errors_is_the_given_path() {
    let err = parse_pcd(Path::new("in/memory.pcd"), b"VERSION 0.7\n").expect_err("no DATA");
    assert_eq!(err.path(), Path::new("in/memory.pcd"));
}
