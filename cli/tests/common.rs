//! Shared helpers of the end-to-end tests: locating the shared data, loading configs.
#![allow(dead_code)]

use std::path::PathBuf;

use mlmap::config::RawConfig;

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The shared data folder beside the checkout, or `None` (and a message) if absent.
pub fn shared_data(sub: &str) -> Option<PathBuf> {
    let p = repo().join("../shared/data").join(sub);
    if p.exists() {
        Some(p)
    } else {
        mlmap::core::testing::skip(&format!("shared data not found at {}", p.display()));
        None
    }
}

pub fn config(method: &str, dataset: &str, sets: &[&str]) -> RawConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    mlmap::config::load(
        Some(&repo().join("config/methods").join(method)),
        Some(&repo().join("config/datasets").join(dataset)),
        &sets,
    )
    .expect("config loads")
}

/// Maps every scan of the configured dataset.
pub fn map_dataset(cfg: &RawConfig) -> mlmap::core::Map {
    let mut map = mlmap::setup::new_map(cfg).expect("map");
    let source = mlmap::dataset::open(cfg).expect("dataset");
    for i in 0..source.len() {
        map.insert(&source.scan(i).expect("scan")).expect("insert");
    }
    map
}

pub fn within(actual: f64, expected: f64, rel: f64) -> bool {
    (actual - expected).abs() <= rel * expected.abs()
}

/// Runs the `mlmap` binary in the repository root: (success, stdout, stderr).
pub fn mlmap(args: &[&str]) -> (bool, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_mlmap")).args(args).current_dir(repo()).output().unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

/// Runs `mlmap` and parses its stdout as JSON; fails the test if it fails.
pub fn json(args: &[&str]) -> serde_json::Value {
    let (ok, out, err) = mlmap(args);
    assert!(ok, "mlmap {args:?}: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("not JSON ({e}): {out}"))
}
