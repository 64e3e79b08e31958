//! Shared helpers of the integration tests (included with `mod common;`).
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use mlmap_sim::{SyntheticConfig, SyntheticWorld};

/// The repository root (the workspace above this crate).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The committed model.
pub fn model_path() -> PathBuf {
    repo_root().join("models").join("mtl_tiny.onnx")
}

/// Whether onnxruntime can be found; prints why a test is skipped otherwise.
pub fn runtime_available(test: &str) -> bool {
    match mlmap_frontend::runtime::locate_library() {
        Ok(_) => true,
        Err(e) => {
            mlmap_core::testing::skip(&format!("{test}: {e}"));
            false
        }
    }
}

pub fn world() -> SyntheticWorld {
    SyntheticWorld::generate(&SyntheticConfig::default()).expect("default synthetic world")
}
