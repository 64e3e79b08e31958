//! Locating and loading the ONNX Runtime shared library.
//!
//! `ort` is built with `load-dynamic`: nothing is linked at build time and the
//! library is opened at run time. The search order is
//!
//! 1. the `ORT_DYLIB_PATH` environment variable (must name an existing file);
//! 2. a project virtual environment: for the current directory and each of its
//!    parents, `.venv/lib/python3*/site-packages/onnxruntime/capi/libonnxruntime.so*`
//!    (the PyPI `onnxruntime` wheel, installed by `scripts/setup.sh`).
//!
//! Failures are returned as [`RuntimeError`], never as panics.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use ort::environment::Environment;

/// The environment variable that names the ONNX Runtime library explicitly.
pub const DYLIB_ENV: &str = "ORT_DYLIB_PATH";

/// Why the ONNX Runtime could not be made available.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    #[error("{DYLIB_ENV} is set to `{}`, but that file does not exist", path.display())]
    EnvPathMissing { path: PathBuf },
    #[error(
        "ONNX Runtime library not found: {DYLIB_ENV} is not set and no \
         .venv/lib/python3*/site-packages/onnxruntime/capi/libonnxruntime.so* exists in `{}` \
         or its parents; set {DYLIB_ENV} or run scripts/setup.sh",
        start.display()
    )]
    NotFound { start: PathBuf },
    #[error("ONNX Runtime library `{}` does not exist; set {DYLIB_ENV} or run scripts/setup.sh", path.display())]
    LibraryMissing { path: PathBuf },
    #[error("cannot load the ONNX Runtime library `{}`: {message}", path.display())]
    Load { path: PathBuf, message: String },
    #[error("cannot determine the current directory: {0}")]
    CurrentDir(#[source] std::io::Error),
}

/// Finds the library: `ORT_DYLIB_PATH`, else a `.venv` in the current
/// directory or one of its parents.
pub fn locate_library() -> Result<PathBuf, RuntimeError> {
    let cwd = std::env::current_dir().map_err(RuntimeError::CurrentDir)?;
    locate_library_with(std::env::var_os(DYLIB_ENV), &cwd)
}

/// [`locate_library`] with the environment variable's value and the starting
/// directory given explicitly (no process state is read).
pub fn locate_library_with(env_value: Option<OsString>, start: &Path) -> Result<PathBuf, RuntimeError> {
    if let Some(value) = env_value.filter(|v| !v.is_empty()) {
        let path = PathBuf::from(value);
        return if path.is_file() { Ok(path) } else { Err(RuntimeError::EnvPathMissing { path }) };
    }
    start.ancestors().find_map(find_in_venv).ok_or_else(|| RuntimeError::NotFound { start: start.to_path_buf() })
}

/// `dir/.venv/lib/python3*/site-packages/onnxruntime/capi/libonnxruntime.so*`,
/// preferring the fully versioned file name (the real library, not a link).
fn find_in_venv(dir: &Path) -> Option<PathBuf> {
    let lib = dir.join(".venv").join("lib");
    let mut pythons: Vec<PathBuf> = std::fs::read_dir(&lib)
        .ok()?
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with("python3"))
        .map(|e| e.path())
        .collect();
    pythons.sort();
    for python in pythons.iter().rev() {
        let capi = python.join("site-packages").join("onnxruntime").join("capi");
        let Ok(entries) = std::fs::read_dir(&capi) else { continue };
        let mut libs: Vec<PathBuf> = entries
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().starts_with("libonnxruntime.so"))
            .map(|e| e.path())
            .filter(|p| p.is_file())
            .collect();
        // Longest name first: `libonnxruntime.so.1.32.0` before `libonnxruntime.so`.
        libs.sort_by_key(|p| std::cmp::Reverse(p.as_os_str().len()));
        if let Some(found) = libs.into_iter().next() {
            return Some(found);
        }
    }
    None
}

/// The process-wide ONNX Runtime environment (onnxruntime allows one per
/// process; `ort` refuses to build a second even after the first is dropped).
static ENVIRONMENT: Mutex<Option<(Environment, PathBuf)>> = Mutex::new(None);

/// The shared environment, loading the library found by [`locate_library`]
/// on first use.
pub fn environment() -> Result<Environment, RuntimeError> {
    if let Some(env) = current() {
        return Ok(env);
    }
    let path = locate_library()?;
    environment_from(&path)
}

/// The shared environment, loading the library at `path` on first use. When an
/// environment already exists it is returned (the library of a process can be
/// loaded only once), provided `path` exists.
pub fn environment_from(path: &Path) -> Result<Environment, RuntimeError> {
    if !path.is_file() {
        return Err(RuntimeError::LibraryMissing { path: path.to_path_buf() });
    }
    let mut guard = ENVIRONMENT.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((env, _)) = guard.as_ref() {
        return Ok(env.clone());
    }
    let load = |message: String| RuntimeError::Load { path: path.to_path_buf(), message };
    let builder = ort::init_from(path).map_err(|e| load(e.to_string()))?;
    let env = builder.with_name("mlmap-frontend").build().map_err(|e| load(e.to_string()))?;
    *guard = Some((env.clone(), path.to_path_buf()));
    Ok(env)
}

/// The library the shared environment was loaded from, if it is loaded.
pub fn loaded_library() -> Option<PathBuf> {
    let guard = ENVIRONMENT.lock().unwrap_or_else(|e| e.into_inner());
    guard.as_ref().map(|(_, p)| p.clone())
}

fn current() -> Option<Environment> {
    let guard = ENVIRONMENT.lock().unwrap_or_else(|e| e.into_inner());
    guard.as_ref().map(|(env, _)| env.clone())
}
