//! Writing a file so that readers see the old or the new content, never a
//! part. On Linux the content goes into an unnamed file (`O_TMPFILE`) in the
//! target's folder, is flushed to disk, then linked under a temporary name and
//! renamed over the target at once: a process killed while writing leaves no
//! file behind. Elsewhere (or where the filesystem has no `O_TMPFILE`) a named
//! temporary file is written and renamed. On error the old file is untouched.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// Writes `path` atomically with `write`; an error names the path.
pub fn write_atomic(path: &Path, write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> std::io::Result<()> {
    let named = |e: std::io::Error| std::io::Error::new(e.kind(), format!("cannot write {}: {e}", path.display()));
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let fill = |file: File| -> std::io::Result<File> {
        let mut w = BufWriter::new(file);
        write(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        Ok(file)
    };
    match unnamed::create_in(dir) {
        Some(file) => {
            let file = fill(file.map_err(named)?).map_err(named)?;
            unnamed::publish(&file, dir, path).map_err(named)?;
        }
        None => {
            let tmp = tempfile::NamedTempFile::new_in(dir).map_err(named)?;
            let (file, tmp_path) = tmp.into_parts();
            // The path guard removes the temporary file if anything below fails.
            let file = fill(file).map_err(named)?;
            set_readable(&file).map_err(named)?;
            tmp_path.persist(path).map_err(|e| named(e.error))?;
        }
    }
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all(); // makes the rename durable where the filesystem supports it
    }
    Ok(())
}

#[cfg(target_os = "linux")]
mod unnamed {
    use std::ffi::CString;
    use std::fs::File;
    use std::os::unix::ffi::OsStrExt;
    use std::os::unix::io::{AsRawFd, FromRawFd};
    use std::path::Path;

    /// An unnamed file in `dir`, or `None` where the filesystem has no `O_TMPFILE`.
    pub fn create_in(dir: &Path) -> Option<std::io::Result<File>> {
        let c = CString::new(dir.as_os_str().as_bytes()).ok()?;
        // SAFETY: a valid C string; the returned descriptor is owned by the File.
        let fd = unsafe { libc::open(c.as_ptr(), libc::O_TMPFILE | libc::O_WRONLY | libc::O_CLOEXEC, 0o644) };
        if fd >= 0 {
            return Some(Ok(unsafe { File::from_raw_fd(fd) }));
        }
        let e = std::io::Error::last_os_error();
        match e.raw_os_error() {
            // No O_TMPFILE here: the caller falls back to a named temporary file.
            Some(libc::EOPNOTSUPP | libc::EISDIR | libc::EINVAL) => None,
            _ => Some(Err(e)),
        }
    }

    /// Gives the written file a temporary name in `dir`, then renames it over `path`.
    pub fn publish(file: &File, dir: &Path, path: &Path) -> std::io::Result<()> {
        let proc_path = CString::new(format!("/proc/self/fd/{}", file.as_raw_fd())).expect("no NUL");
        for attempt in 0..16u32 {
            let name = dir.join(format!(".mlmap-{}-{}-{attempt}.tmp", std::process::id(), unique()));
            let c = CString::new(name.as_os_str().as_bytes())
                .map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidInput, "a NUL byte in the path"))?;
            // SAFETY: valid C strings; linkat does not keep them.
            let linked = unsafe {
                libc::linkat(libc::AT_FDCWD, proc_path.as_ptr(), libc::AT_FDCWD, c.as_ptr(), libc::AT_SYMLINK_FOLLOW)
            };
            if linked != 0 {
                let e = std::io::Error::last_os_error();
                if e.kind() == std::io::ErrorKind::AlreadyExists {
                    continue;
                }
                return Err(e);
            }
            return std::fs::rename(&name, path).inspect_err(|_| {
                let _ = std::fs::remove_file(&name);
            });
        }
        Err(std::io::Error::new(std::io::ErrorKind::AlreadyExists, "no free temporary name"))
    }

    fn unique() -> u64 {
        use std::sync::atomic::{AtomicU64, Ordering};
        static NEXT: AtomicU64 = AtomicU64::new(0);
        NEXT.fetch_add(1, Ordering::Relaxed)
    }
}

#[cfg(not(target_os = "linux"))]
mod unnamed {
    use std::fs::File;
    use std::path::Path;

    pub fn create_in(_: &Path) -> Option<std::io::Result<File>> {
        None
    }

    pub fn publish(_: &File, _: &Path, _: &Path) -> std::io::Result<()> {
        unreachable!("create_in never gives a file here")
    }
}

/// Writes `bytes` to `path` atomically.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_atomic(path, |w| w.write_all(bytes))
}

/// Temporary files are created private; an output is an ordinary file.
#[cfg(unix)]
fn set_readable(f: &File) -> std::io::Result<()> {
    use std::os::unix::fs::PermissionsExt;
    f.set_permissions(std::fs::Permissions::from_mode(0o644))
}

#[cfg(not(unix))]
fn set_readable(_: &File) -> std::io::Result<()> {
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
