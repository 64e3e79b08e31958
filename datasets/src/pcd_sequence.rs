//! A folder of numbered PCD scans, `dir/prefix_<n>.pcd` for n = 1..=scan_num
//! (the LA3DM / BKISemanticMapping naming).

use std::path::{Path, PathBuf};

use mlmap_core::Scan;

use crate::error::DatasetError;
use crate::pcd::read_pcd;

#[derive(Clone, Debug)]
pub struct PcdSequence {
    dir: PathBuf,
    prefix: String,
    scan_num: usize,
}

impl PcdSequence {
    /// Scans `dir/prefix_1.pcd ..= dir/prefix_<scan_num>.pcd`; files are read on demand.
    pub fn new(dir: impl Into<PathBuf>, prefix: impl Into<String>, scan_num: usize) -> Self {
        PcdSequence { dir: dir.into(), prefix: prefix.into(), scan_num }
    }

    /// Like [`PcdSequence::new`] with `scan_num` = how many of `prefix_1.pcd`,
    /// `prefix_2.pcd`, ... exist without a gap.
    pub fn discover(dir: impl Into<PathBuf>, prefix: impl Into<String>) -> Self {
        let mut sequence = PcdSequence::new(dir, prefix, 0);
        while sequence.file(sequence.scan_num + 1).is_file() {
            sequence.scan_num += 1;
        }
        sequence
    }

    pub fn len(&self) -> usize {
        self.scan_num
    }

    pub fn is_empty(&self) -> bool {
        self.scan_num == 0
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The file of scan index `i` (0-based), i.e. `prefix_<i + 1>.pcd`.
    pub fn path(&self, i: usize) -> PathBuf {
        self.file(i + 1)
    }

    fn file(&self, number: usize) -> PathBuf {
        self.dir.join(format!("{}_{number}.pcd", self.prefix))
    }

    pub fn scan(&self, i: usize) -> Result<Scan, DatasetError> {
        if i >= self.scan_num {
            return Err(DatasetError::ScanIndex { path: self.dir.clone(), index: i, len: self.scan_num });
        }
        read_pcd(self.path(i))
    }

    pub fn describe(&self) -> String {
        format!("PCD sequence {}: {}_1..={}.pcd", self.dir.display(), self.prefix, self.scan_num)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_data::{assert_names_file, shared_data};

    #[test]
    fn discovers_the_twelve_sim_scans() {
        let Some(data) = shared_data() else { return };
        let sequence = PcdSequence::discover(data.join("la3dm-sim/sim_structured"), "sim_structured");
        assert_eq!(sequence.len(), 12);
        assert_eq!(sequence.scan(11).expect("last scan").len(), 3500);
    }

    #[test]
    fn missing_files_and_indices_are_errors() {
        let dir = tempfile::tempdir().expect("temp dir");
        let sequence = PcdSequence::new(dir.path(), "scan", 2);
        assert_eq!(sequence.path(0), dir.path().join("scan_1.pcd"));
        let err = sequence.scan(0).expect_err("no file");
        assert_names_file(&err, &dir.path().join("scan_1.pcd"));
        let err = sequence.scan(2).expect_err("index 2 of 2");
        assert!(matches!(err, DatasetError::ScanIndex { index: 2, len: 2, .. }), "{err}");
        assert!(PcdSequence::discover(dir.path(), "scan").is_empty());
    }
}
