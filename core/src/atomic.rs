//! Writing a file so that readers see the old or the new content, never a
//! part: a temporary file in the same folder, written, flushed to disk, then
//! renamed over the target. On error the temporary file is removed and the
//! old file is untouched.

use std::io::{BufWriter, Write};
use std::path::Path;

/// Writes `path` atomically with `write`; an error names the path.
pub fn write_atomic(path: &Path, write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> std::io::Result<()> {
    let named = |e: std::io::Error| std::io::Error::new(e.kind(), format!("cannot write {}: {e}", path.display()));
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let tmp = tempfile::NamedTempFile::new_in(dir).map_err(named)?;
    let mut w = BufWriter::new(tmp);
    write(&mut w).map_err(named)?;
    let tmp = w.into_inner().map_err(|e| named(e.into_error()))?;
    tmp.as_file().sync_all().map_err(named)?;
    set_readable(tmp.as_file()).map_err(named)?;
    tmp.persist(path).map_err(|e| named(e.error))?;
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all(); // makes the rename durable where the filesystem supports it
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_atomic(path, |w| w.write_all(bytes))
}

/// Temporary files are created private; an output is an ordinary file.
#[cfg(unix)]
fn set_readable(f: &std::fs::File) -> std::io::Result<()> {
    use std::os::unix::fs::PermissionsExt;
    f.set_permissions(std::fs::Permissions::from_mode(0o644))
}

#[cfg(not(unix))]
fn set_readable(_: &std::fs::File) -> std::io::Result<()> {
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_keeps_the_old_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.txt");
        write_bytes_atomic(&path, b"old").unwrap();
        let e = write_atomic(&path, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("disk full"))
        })
        .unwrap_err();
        assert!(e.to_string().contains("out.txt") && e.to_string().contains("disk full"), "{e}");
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "a temporary file was left");
        write_bytes_atomic(&path, b"new").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
    }

    #[test]
    fn a_missing_folder_is_an_error_naming_the_file() {
        let e = write_bytes_atomic(Path::new("/nonexistent-mlmap-dir/x.bin"), b"x").unwrap_err();
        assert!(e.to_string().contains("x.bin"), "{e}");
    }
}
