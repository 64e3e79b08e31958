//! KITTI binary files: `velodyne/NNNNNN.bin` (float32 x y z remission per point,
//! little endian) and `<labels>/NNNNNN.label` (one uint32 per point).

use std::path::Path;

use crate::error::{read_bytes, DatasetError};

/// Bytes of one velodyne point record.
pub(crate) const VELODYNE_RECORD: u64 = 16;

/// Points and remission of one velodyne file.
pub(crate) fn read_velodyne(path: &Path) -> Result<(Vec<[f32; 3]>, Vec<f32>), DatasetError> {
    let bytes = read_bytes(path)?;
    velodyne_point_count(path, bytes.len() as u64)?;
    let value = |record: &[u8], i: usize| {
        f32::from_le_bytes([record[4 * i], record[4 * i + 1], record[4 * i + 2], record[4 * i + 3]])
    };
    let records = bytes.chunks_exact(VELODYNE_RECORD as usize);
    let points = records.clone().map(|r| [value(r, 0), value(r, 1), value(r, 2)]).collect();
    let remission = records.map(|r| value(r, 3)).collect();
    Ok((points, remission))
}

/// The number of points a velodyne file of `size` bytes holds.
pub(crate) fn velodyne_point_count(path: &Path, size: u64) -> Result<usize, DatasetError> {
    if size == 0 {
        return Err(DatasetError::EmptyFile { path: path.to_path_buf() });
    }
    if !size.is_multiple_of(VELODYNE_RECORD) {
        return Err(DatasetError::SizeNotMultiple {
            path: path.to_path_buf(),
            what: "velodyne scan",
            size,
            record: VELODYNE_RECORD,
        });
    }
    Ok((size / VELODYNE_RECORD) as usize)
}

/// Raw SemanticKITTI ids (low 16 bits; the high 16 are the instance) of a label
/// file that must hold exactly `points` labels.
pub(crate) fn read_raw_labels(path: &Path, points: usize) -> Result<Vec<u32>, DatasetError> {
    let bytes = read_bytes(path)?;
    if bytes.len() % 4 != 0 {
        return Err(DatasetError::SizeNotMultiple {
            path: path.to_path_buf(),
            what: "label file",
            size: bytes.len() as u64,
            record: 4,
        });
    }
    if bytes.len() / 4 != points {
        return Err(DatasetError::LabelCount { path: path.to_path_buf(), labels: bytes.len() / 4, points });
    }
    Ok(bytes.chunks_exact(4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) & 0xFFFF).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_data::assert_names_file;

    fn fixture(name: &str, bytes: &[u8]) -> (tempfile::TempDir, std::path::PathBuf) {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).expect("write fixture");
        (dir, path)
    }

    #[test]
    fn velodyne_records_are_xyz_and_remission() {
        let bytes: Vec<u8> =
            [1.0f32, 2.0, 3.0, 0.5, -1.0, -2.0, -3.0, 0.25].iter().flat_map(|v| v.to_le_bytes()).collect();
        let (_dir, path) = fixture("000000.bin", &bytes);
        let (points, remission) = read_velodyne(&path).expect("reads");
        assert_eq!(points, vec![[1.0, 2.0, 3.0], [-1.0, -2.0, -3.0]]);
        assert_eq!(remission, vec![0.5, 0.25]);
    }

    #[test]
    fn velodyne_size_must_be_a_positive_multiple_of_16() {
        let (_dir, path) = fixture("000000.bin", &[0; 20]);
        let err = read_velodyne(&path).expect_err("20 bytes");
        assert!(matches!(err, DatasetError::SizeNotMultiple { size: 20, record: 16, .. }), "{err}");
        assert_names_file(&err, &path);
        let (_dir, path) = fixture("000000.bin", &[]);
        assert!(matches!(read_velodyne(&path), Err(DatasetError::EmptyFile { .. })));
    }

    #[test]
    fn labels_drop_the_instance_bits_and_must_match_the_point_count() {
        let bytes: Vec<u8> = [(7u32 << 16) | 40, 252].iter().flat_map(|v| v.to_le_bytes()).collect();
        let (_dir, path) = fixture("000000.label", &bytes);
        assert_eq!(read_raw_labels(&path, 2).ok(), Some(vec![40, 252]));
        let err = read_raw_labels(&path, 3).expect_err("3 points");
        assert!(matches!(err, DatasetError::LabelCount { labels: 2, points: 3, .. }), "{err}");
        assert_names_file(&err, &path);
        let (_dir, path) = fixture("000000.label", &[0; 7]);
        assert!(matches!(read_raw_labels(&path, 2), Err(DatasetError::SizeNotMultiple { size: 7, .. })));
    }
}
