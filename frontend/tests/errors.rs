//! A missing model file and a missing library give clear errors, not panics.

mod common;

use std::ffi::OsString;
use std::path::Path;

use mlmap_frontend::runtime::{self, RuntimeError};
use mlmap_frontend::{Segmenter, SegmenterError};

#[test]
fn missing_model_names_the_file() {
    let missing = Path::new("no/such/dir/model.onnx");
    let err = Segmenter::load(missing, 1).unwrap_err();
    assert!(matches!(err, SegmenterError::ModelNotFound { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(msg.contains("no/such/dir/model.onnx") && msg.contains("does not exist"), "{msg}");
}

#[test]
fn missing_library_at_explicit_path() {
    let err = runtime::environment_from(Path::new("no/such/libonnxruntime.so.1.32.0")).unwrap_err();
    assert!(matches!(err, RuntimeError::LibraryMissing { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(msg.contains("no/such/libonnxruntime.so.1.32.0"), "{msg}");
    assert!(msg.contains("ORT_DYLIB_PATH") && msg.contains("scripts/setup.sh"), "{msg}");
}

#[test]
fn env_variable_naming_a_missing_file() {
    let dir = tempfile::tempdir().unwrap();
    let bogus = dir.path().join("libonnxruntime.so");
    let err = runtime::locate_library_with(Some(OsString::from(&bogus)), dir.path()).unwrap_err();
    assert!(matches!(err, RuntimeError::EnvPathMissing { .. }), "{err:?}");
    assert!(err.to_string().contains("ORT_DYLIB_PATH"), "{err}");
}

#[test]
fn no_venv_anywhere_up_the_tree() {
    let dir = tempfile::tempdir().unwrap();
    let err = runtime::locate_library_with(None, dir.path()).unwrap_err();
    assert!(matches!(err, RuntimeError::NotFound { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(msg.contains("set ORT_DYLIB_PATH or run scripts/setup.sh"), "{msg}");
}

#[test]
fn a_file_that_is_not_a_library_is_a_load_error() {
    // Only meaningful before a library is loaded into this process: afterwards
    // onnxruntime is already initialised and the path is not opened again.
    if runtime::loaded_library().is_some() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let fake = dir.path().join("libonnxruntime.so.1.32.0");
    std::fs::write(&fake, b"not a shared library").unwrap();
    match runtime::environment_from(&fake) {
        Err(RuntimeError::Load { path, message }) => {
            assert_eq!(path, fake);
            assert!(!message.is_empty());
        }
        other => panic!("expected a load error, got {other:?}"),
    }
}

#[test]
fn venv_layout_is_found_from_a_subdirectory() {
    let dir = tempfile::tempdir().unwrap();
    let capi = dir.path().join(".venv/lib/python3.11/site-packages/onnxruntime/capi");
    std::fs::create_dir_all(&capi).unwrap();
    std::fs::write(capi.join("libonnxruntime.so.1.32.0"), b"x").unwrap();
    std::fs::write(capi.join("libonnxruntime_providers_shared.so"), b"x").unwrap();
    let sub = dir.path().join("a/b");
    std::fs::create_dir_all(&sub).unwrap();
    let found = runtime::locate_library_with(None, &sub).unwrap();
    assert_eq!(found, capi.join("libonnxruntime.so.1.32.0"));
    let _ = common::repo_root();
}
