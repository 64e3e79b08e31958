//! Where the tests find the shared real data (never copied into the repository).

use std::path::{Path, PathBuf};

/// `../shared/data` beside the workspace, or `None` (after saying so) when a
/// clone has no shared folder.
pub(crate) fn shared_data() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data");
    if dir.is_dir() {
        Some(dir)
    } else {
        mlmap_core::testing::skip(&format!("shared data not found at {}", dir.display()));
        None
    }
}

/// Asserts that an error message names the file it is about.
pub(crate) fn assert_names_file(err: &crate::DatasetError, path: &Path) {
    let message = err.to_string();
    assert!(message.contains(&path.display().to_string()), "error does not name {}: {message}", path.display());
}
