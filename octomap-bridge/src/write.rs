//! Saving trees as `.bt` and `.ot` files, or their bodies in memory (what an
//! `octomap_msgs/Octomap` message carries). liboctomap serialises into memory and Rust
//! writes the file, so a failure is an `io::Error` naming the path.

use std::fs;
use std::io::Write;
use std::path::Path;

use crate::error::Error;
use crate::ffi;
use crate::kind::TreeKind;
use crate::tree::{OcTree, Tree};

impl OcTree {
    /// Writes a `.bt` file (liboctomap's compact binary format): only whether each leaf
    /// is free or occupied survives, not its log-odds. Unlike liboctomap's
    /// `writeBinary`, this leaves the tree itself unchanged (it uses `writeBinaryConst`);
    /// call [`to_max_likelihood`](Tree::to_max_likelihood) and [`prune`](Tree::prune)
    /// first for the smallest file.
    pub fn write_bt(&self, path: impl AsRef<Path>) -> Result<(), Error> {
        let path = path.as_ref();
        let bytes = ffi::serialize_binary(self.native())
            .map_err(|exception| Error::octomap(describe("writing", path), exception))?;
        write_file(path, bytes.as_bytes())
    }

    /// The body of a `.bt` file without its text header: liboctomap's `writeBinaryData`,
    /// which octomap_msgs' `binaryMapToMsg` puts in a binary message's `data`. Read it
    /// back with [`from_binary_data`](OcTree::from_binary_data).
    pub fn binary_data(&self) -> Result<Vec<u8>, Error> {
        let bytes = ffi::serialize_binary_body(self.native())
            .map_err(|exception| Error::octomap("serialising the binary tree data", exception))?;
        Ok(bytes.as_bytes().to_vec())
    }
}

impl<K: TreeKind> Tree<K> {
    /// Writes an `.ot` file (liboctomap's `AbstractOcTree::write`): every node's log-odds
    /// (and colour), losslessly. Refreshes inner nodes first if leaves changed lazily,
    /// which is why it needs `&mut self`.
    pub fn write_ot(&mut self, path: impl AsRef<Path>) -> Result<(), Error> {
        self.refresh_inner_nodes();
        let path = path.as_ref();
        let bytes = ffi::serialize_full(self.native())
            .map_err(|exception| Error::octomap(describe("writing", path), exception))?;
        write_file(path, bytes.as_bytes())
    }

    /// The body of an `.ot` file without its text header: liboctomap's `writeData`, which
    /// octomap_msgs' `fullMapToMsg` puts in a full message's `data`. Refreshes inner nodes
    /// first, as [`write_ot`](Self::write_ot) does. Read it back with
    /// [`from_full_data`](Tree::from_full_data).
    pub fn full_data(&mut self) -> Result<Vec<u8>, Error> {
        self.refresh_inner_nodes();
        let bytes = ffi::serialize_full_body(self.native())
            .map_err(|exception| Error::octomap("serialising the full tree data", exception))?;
        Ok(bytes.as_bytes().to_vec())
    }
}

fn describe(action: &str, path: &Path) -> String {
    format!("{action} {}", path.display())
}

/// Writes atomically (a temporary file in the same folder, renamed over the
/// target), so a full disk or a crash leaves the old file, not a truncated one.
fn write_file(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let err = |source| Error::Write { path: path.to_owned(), source };
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(err)?;
    tmp.write_all(bytes).map_err(err)?;
    tmp.as_file().sync_all().map_err(err)?;
    #[cfg(unix)]
    {
        // Temporary files are created private; the output is an ordinary file.
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file().set_permissions(fs::Permissions::from_mode(0o644)).map_err(err)?;
    }
    tmp.persist(path).map_err(|e| err(e.error))?;
    Ok(())
}
