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
