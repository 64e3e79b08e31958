//! A run's output folder replaced as a whole, so that a crash at any moment
//! leaves either the previous run's outputs or the new ones, never a mixture.
//!
//! The new outputs are written into a stage folder beside the target, which
//! starts as a hard-linked copy of what the target holds besides the outputs
//! (a user's own files survive). Committing swaps the two folders in one
//! `renameat2(RENAME_EXCHANGE)` and removes the old one. Where a swap cannot
//! be done (the target holds the working directory, no `renameat2`, a
//! hard link fails) the outputs are renamed into the target one by one, and
//! [`StagedDir::is_whole`] says so.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// The stage of an output folder; removed on drop unless committed.
pub struct StagedDir {
    target: PathBuf,
    stage: PathBuf,
    outputs: Vec<String>,
    whole: bool,
    committed: bool,
}

const STAGE_TAG: &str = ".mlmap-stage-";

impl StagedDir {
    /// Stages a new content of `target`, whose files named in `outputs` the
    /// run writes; everything else in `target` is carried over.
    pub fn new(target: &Path, outputs: &[&str]) -> io::Result<Self> {
        let named =
            |e: io::Error| io::Error::new(e.kind(), format!("cannot stage outputs for {}: {e}", target.display()));
        if target.exists() && !target.is_dir() {
            return Err(named(io::Error::other("it is not a folder")));
        }
        let name = target
            .file_name()
            .ok_or_else(|| named(io::Error::new(io::ErrorKind::InvalidInput, "the path has no folder name")))?
            .to_string_lossy()
            .into_owned();
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        fs::create_dir_all(&parent).map_err(named)?;
        remove_stale_stages(&parent, &name);
        let stage = parent.join(format!(".{name}{STAGE_TAG}{}-{}", std::process::id(), unique()));
        fs::create_dir(&stage).map_err(named)?;
        let mut staged = StagedDir {
            target: target.to_path_buf(),
            stage,
            outputs: outputs.iter().map(|s| s.to_string()).collect(),
            whole: !holds_working_dir(target),
            committed: false,
        };
        if staged.whole && target.is_dir() && carry_over(target, &staged.stage, &staged.outputs).is_err() {
            staged.whole = false;
        }
        Ok(staged)
    }

    /// Where the run writes its outputs.
    pub fn path(&self) -> &Path {
        &self.stage
    }

    /// Whether the commit replaces the folder at once (else file by file).
    pub fn is_whole(&self) -> bool {
        self.whole
    }

    /// Puts the staged outputs in place.
    pub fn commit(mut self) -> io::Result<()> {
        let named = |e: io::Error| io::Error::new(e.kind(), format!("cannot replace {}: {e}", self.target.display()));
        if !self.target.exists() {
            fs::rename(&self.stage, &self.target).map_err(named)?;
            self.committed = true;
            return Ok(());
        }
        if self.whole && exchange(&self.stage, &self.target).is_ok() {
            self.committed = true;
            // The stage now holds the previous outputs.
            let _ = fs::remove_dir_all(&self.stage);
            return Ok(());
        }
        for name in &self.outputs {
            let from = self.stage.join(name);
            if from.exists() {
                fs::rename(&from, self.target.join(name)).map_err(named)?;
            }
        }
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.stage);
        }
    }
}

fn unique() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(0);
    NEXT.fetch_add(1, Ordering::Relaxed)
}

/// Swapping the folder the shell stands in would leave it in a deleted one.
fn holds_working_dir(target: &Path) -> bool {
    match (std::env::current_dir().and_then(fs::canonicalize), fs::canonicalize(target)) {
        (Ok(cwd), Ok(t)) => cwd.starts_with(t),
        _ => false,
    }
}

/// Hard-links everything in `from` but the outputs into `to`, recursively.
fn carry_over(from: &Path, to: &Path, outputs: &[String]) -> io::Result<()> {
    for entry in fs::read_dir(from)? {
        let entry = entry?;
        let name = entry.file_name();
        if outputs.iter().any(|o| name.to_str() == Some(o.as_str())) {
            continue;
        }
        link_tree(&entry.path(), &to.join(&name))?;
    }
    Ok(())
}

fn link_tree(from: &Path, to: &Path) -> io::Result<()> {
    let kind = fs::symlink_metadata(from)?.file_type();
    if kind.is_dir() {
        fs::create_dir(to)?;
        for entry in fs::read_dir(from)? {
            let entry = entry?;
            link_tree(&entry.path(), &to.join(entry.file_name()))?;
        }
        Ok(())
    } else if kind.is_symlink() {
        symlink(&fs::read_link(from)?, to)
    } else {
        fs::hard_link(from, to)
    }
}

#[cfg(unix)]
fn symlink(target: &Path, at: &Path) -> io::Result<()> {
    std::os::unix::fs::symlink(target, at)
}

#[cfg(not(unix))]
fn symlink(_: &Path, _: &Path) -> io::Result<()> {
    Err(io::Error::other("symbolic links are not carried over here"))
}

/// Stages left by a killed run into the same target (their process is gone).
fn remove_stale_stages(parent: &Path, name: &str) {
    let prefix = format!(".{name}{STAGE_TAG}");
    let Ok(entries) = fs::read_dir(parent) else { return };
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let Some(rest) = file_name.to_str().and_then(|n| n.strip_prefix(&prefix)) else { continue };
        let Some(pid) = rest.split('-').next().and_then(|p| p.parse::<u32>().ok()) else { continue };
        if !process_alive(pid) {
            let _ = fs::remove_dir_all(entry.path());
        }
    }
}

#[cfg(target_os = "linux")]
fn process_alive(pid: u32) -> bool {
    Path::new("/proc").join(pid.to_string()).exists()
}

#[cfg(not(target_os = "linux"))]
fn process_alive(pid: u32) -> bool {
    pid == std::process::id()
}

#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> io::Result<()> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let c = |p: &Path| CString::new(p.as_os_str().as_bytes()).map_err(|_| io::Error::other("a NUL byte in the path"));
    let (a, b) = (c(a)?, c(b)?);
    // SAFETY: valid C strings, not kept by the call.
    let r = unsafe { libc::renameat2(libc::AT_FDCWD, a.as_ptr(), libc::AT_FDCWD, b.as_ptr(), libc::RENAME_EXCHANGE) };
    if r == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> io::Result<()> {
    Err(io::Error::other("no atomic folder exchange here"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    #[test]
    fn a_commit_replaces_the_outputs_and_keeps_the_users_files() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("run");
        fs::create_dir_all(out.join("notes")).unwrap();
        fs::write(out.join("map.mlmap"), "old map").unwrap();
        fs::write(out.join("summary.json"), "old summary").unwrap();
        fs::write(out.join("notes/a.txt"), "mine").unwrap();
        let staged = StagedDir::new(&out, &["map.mlmap", "summary.json"]).unwrap();
        assert!(staged.is_whole());
        fs::write(staged.path().join("map.mlmap"), "new map").unwrap();
        // Until the commit the target is untouched, and a second output is missing.
        assert_eq!(fs::read_to_string(out.join("map.mlmap")).unwrap(), "old map");
        staged.commit().unwrap();
        assert_eq!(fs::read_to_string(out.join("map.mlmap")).unwrap(), "new map");
        assert!(!out.join("summary.json").exists(), "the old summary must not sit beside the new map");
        assert_eq!(fs::read_to_string(out.join("notes/a.txt")).unwrap(), "mine");
        assert_eq!(names(root.path()), ["run"], "the stage and the old folder are gone");
    }

    #[test]
    fn a_dropped_stage_leaves_the_target_as_it_was_and_stale_stages_are_removed() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("run");
        fs::create_dir(&out).unwrap();
        fs::write(out.join("map.mlmap"), "old").unwrap();
        // A stage of a process that no longer exists (pid numbers stay below 2^22 on Linux).
        fs::create_dir(root.path().join(format!(".run{STAGE_TAG}4294967-0"))).unwrap();
        let staged = StagedDir::new(&out, &["map.mlmap"]).unwrap();
        fs::write(staged.path().join("map.mlmap"), "half").unwrap();
        drop(staged);
        assert_eq!(fs::read_to_string(out.join("map.mlmap")).unwrap(), "old");
        assert_eq!(names(root.path()), ["run"]);
    }

    #[test]
    fn a_new_target_is_created_and_a_file_in_its_place_is_an_error() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("a/b");
        let staged = StagedDir::new(&out, &["x"]).unwrap();
        fs::write(staged.path().join("x"), "1").unwrap();
        staged.commit().unwrap();
        assert_eq!(names(&out), ["x"]);
        let file = root.path().join("f");
        fs::write(&file, "").unwrap();
        let e = StagedDir::new(&file, &["x"]).err().unwrap().to_string();
        assert!(e.contains("not a folder") && e.contains('f'), "{e}");
    }
}
