//! KITTI odometry text files: `poses.txt` (one 3x4 camera pose per scan) and
//! `calib.txt` (its `Tr:` line is the velodyne → camera transform).

use std::path::Path;

use mlmap_core::Transform;

use crate::error::{parse_exact_numbers, read_text, DatasetError};

/// The first `count` poses of `poses.txt`: line i is the row-major 3x4 pose of scan i.
pub(crate) fn read_poses(path: &Path, count: usize) -> Result<Vec<Transform>, DatasetError> {
    let text = read_text(path)?;
    let lines: Vec<&str> = text.lines().collect();
    // A final newline is not a missing pose, but a blank line in between is a bad one.
    let available = lines.iter().rposition(|l| !l.trim().is_empty()).map_or(0, |i| i + 1);
    (0..count)
        .map(|scan| {
            let line = scan + 1;
            if scan >= available {
                return Err(DatasetError::MissingPose { path: path.to_path_buf(), scan, line, available });
            }
            Ok(Transform::from_row_major(&parse_exact_numbers::<12>(path, line, lines[scan])?))
        })
        .collect()
}

/// The `Tr:` line of `calib.txt`.
pub(crate) fn read_velodyne_to_camera(path: &Path) -> Result<Transform, DatasetError> {
    let text = read_text(path)?;
    for (index, line) in text.lines().enumerate() {
        if let Some(values) = line.trim_start().strip_prefix("Tr:") {
            return Ok(Transform::from_row_major(&parse_exact_numbers::<12>(path, index + 1, values)?));
        }
    }
    Err(DatasetError::MissingEntry { path: path.to_path_buf(), key: "Tr:" })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_data::assert_names_file;

    const POSE: &str = "1 0 0 1 0 1 0 2 0 0 1 3";

    fn fixture(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("file.txt");
        std::fs::write(&path, text).expect("write fixture");
        (dir, path)
    }

    #[test]
    fn poses_are_read_in_order() {
        let (_dir, path) = fixture(&format!("{POSE}\n{}\n", POSE.replace(" 3", " 4")));
        let poses = read_poses(&path, 2).expect("two poses");
        assert_eq!(poses[0].translation(), [1.0, 2.0, 3.0]);
        assert_eq!(poses[1].translation(), [1.0, 2.0, 4.0]);
    }

    #[test]
    fn missing_or_bad_pose_lines_are_errors_naming_the_line() {
        let (_dir, path) = fixture(&format!("{POSE}\n"));
        let err = read_poses(&path, 3).expect_err("only one pose");
        assert!(matches!(err, DatasetError::MissingPose { scan: 1, line: 2, available: 1, .. }), "{err}");
        assert_names_file(&err, &path);

        let (_dir, path) = fixture(&format!("{POSE}\n1 2 3\n"));
        let err = read_poses(&path, 2).expect_err("short line");
        assert!(matches!(err, DatasetError::TokenCount { line: 2, expected: 12, found: 3, .. }), "{err}");

        let (_dir, path) = fixture(&format!("{POSE}\n\n{POSE}\n"));
        assert!(matches!(read_poses(&path, 3), Err(DatasetError::TokenCount { line: 2, found: 0, .. })));

        let (_dir, path) = fixture("");
        assert!(matches!(read_poses(&path, 1), Err(DatasetError::EmptyFile { .. })));
    }

    #[test]
    fn calibration_needs_a_numeric_tr_line() {
        let (_dir, path) = fixture(&format!("P0: {POSE}\nTr: {POSE}\n"));
        assert_eq!(read_velodyne_to_camera(&path).map(|t| t.translation()).ok(), Some([1.0, 2.0, 3.0]));

        let (_dir, path) = fixture("this is not\na calibration file\n");
        let err = read_velodyne_to_camera(&path).expect_err("no Tr");
        assert!(matches!(err, DatasetError::MissingEntry { key: "Tr:", .. }), "{err}");
        assert_names_file(&err, &path);

        let (_dir, path) = fixture("P0: 1 2\nTr: 1 0 0 x 0 1 0 0 0 0 1 0\n");
        let err = read_velodyne_to_camera(&path).expect_err("word in Tr");
        assert!(matches!(err, DatasetError::NotANumber { line: 2, .. }), "{err}");

        let (_dir, path) = fixture("");
        assert!(matches!(read_velodyne_to_camera(&path), Err(DatasetError::EmptyFile { .. })));
    }
}
