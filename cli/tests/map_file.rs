//! The native map file: lossless round trip, continuing a saved map, thread
//! independence, and clear errors on damaged files. The maps are of the
//! built-in synthetic world; one determinism check also runs on SemanticKITTI.

mod common;

use common::{config, map_dataset, shared_data};
use mlmap::core::file;

fn toy(sets: &[&str]) -> mlmap::config::RawConfig {
    let mut all = vec!["scan_num=4"];
    all.extend_from_slice(sets);
    config("semantic_bki.yaml", "synthetic.yaml", &all)
}

/// The map's bytes after mapping `cfg` with `threads` workers.
fn mapped_with(threads: usize, cfg: &mlmap::config::RawConfig) -> Vec<u8> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| file::to_bytes(&map_dataset(cfg)).unwrap())
}

#[test]
fn save_then_load_is_lossless() {
    let map = map_dataset(&toy(&[]));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("toy.mlmap");
    mlmap::setup::save_map(&map, &path).unwrap();
    let back = mlmap::setup::load_map(&path).unwrap();
    assert_eq!(file::to_bytes(&back).unwrap(), file::to_bytes(&map).unwrap());
    assert_eq!(back.value_at([3.05, 0.05, 0.05]).unwrap(), map.value_at([3.05, 0.05, 0.05]).unwrap());
}

#[test]
fn a_loaded_map_continues_exactly_where_it_stopped() {
    let cfg = toy(&[]);
    let source = mlmap::dataset::open(&cfg).unwrap();
    let straight = map_dataset(&cfg);
    let mut first = mlmap::setup::new_map(&cfg).unwrap();
    for i in 0..2 {
        first.insert(&source.scan(i).unwrap()).unwrap();
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("half.mlmap");
    mlmap::setup::save_map(&first, &path).unwrap();
    let mut resumed = mlmap::setup::load_map(&path).unwrap();
    for i in 2..source.len() {
        resumed.insert(&source.scan(i).unwrap()).unwrap();
    }
    assert_eq!(file::to_bytes(&resumed).unwrap(), file::to_bytes(&straight).unwrap());
}

#[test]
fn maps_are_bit_identical_for_any_thread_count() {
    for mode in ["compat=exact", "compat=la3dm", "free_space=dense"] {
        let cfg = toy(&[mode, "scan_num=2"]);
        assert!(mapped_with(1, &cfg) == mapped_with(3, &cfg), "{mode}: 1 vs 3 threads differ");
    }
}

#[test]
fn semantickitti_maps_are_bit_identical_for_any_thread_count() {
    if shared_data("semantickitti/sequences/08").is_none() {
        return;
    }
    for compat in ["compat=exact", "compat=la3dm"] {
        let cfg = config("semantic_bki.yaml", "semantickitti.yaml", &[compat, "scan_num=3"]);
        assert!(mapped_with(1, &cfg) == mapped_with(2, &cfg), "{compat}: 1 vs 2 threads differ");
    }
}

#[test]
fn damaged_files_are_clear_errors() {
    let map = map_dataset(&toy(&["scan_num=2"]));
    let bytes = file::to_bytes(&map).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated", bytes[..bytes.len() / 2].to_vec(), "checksum"),
        (
            "flipped",
            {
                let mut b = bytes.clone();
                let i = b.len() / 3;
                b[i] ^= 0x40;
                b
            },
            "checksum",
        ),
        (
            "magic",
            {
                let mut b = bytes.clone();
                b[0] = b'X';
                b
            },
            "magic",
        ),
        ("empty", Vec::new(), "too short"),
    ];
    for (name, data, want) in cases {
        let path = dir.path().join(format!("{name}.mlmap"));
        std::fs::write(&path, data).unwrap();
        let err = format!("{:#}", mlmap::setup::load_map(&path).err().expect("must fail"));
        assert!(err.contains(want) && err.contains(&format!("{name}.mlmap")), "{name}: {err}");
    }
    let missing = mlmap::setup::load_map(&dir.path().join("nope.mlmap")).err().unwrap();
    assert!(format!("{missing:#}").contains("nope.mlmap"));
}
