//! `mlmap demo` on the built-in synthetic world: the paper's table holds
//! (mapping beats single-frame segmentation, coupling beats traversability
//! mapping alone), coupling lowers the posterior variance, the friction layer
//! converges to the truth, and the map file is reproducible.

use mlmap::core::file;

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn the_demo_reproduces_the_papers_ordering() {
    let dir = tempfile::tempdir().unwrap();
    let m = mlmap_cli::demo::run(dir.path(), &[]).unwrap().metrics;
    for table in [&m, &m["voxel"]] {
        let seg = f(&table["segmentation"]["mean_iou"]);
        let trav = f(&table["traversability_mapping"]["mean_iou"]);
        let coupled = f(&table["semantic_traversability_mapping"]["mean_iou"]);
        assert!(trav > seg, "mapping {trav} <= segmentation {seg}");
        assert!(coupled > trav, "coupling {coupled} <= traversability mapping {trav}");
        for row in ["segmentation", "traversability_mapping", "semantic_traversability_mapping"] {
            for k in ["untraversable_iou", "traversable_iou", "mean_iou"] {
                let v = f(&table[row][k]);
                assert!((0.0..=100.0).contains(&v), "{row}.{k} = {v}");
            }
        }
    }
    assert!(m["pixels"].as_u64().unwrap() > 100_000);
    assert!(f(&m["semantic_miou"]["mapping"]) > f(&m["semantic_miou"]["segmentation"]));
    let v = &m["traversability_variance"];
    assert!(f(&v["semantic_traversability_mapping"]) < f(&v["traversability_mapping"]), "{v}");
    let fr = &m["friction"];
    assert!(f(&fr["mean_abs_error"]) < 0.05 && f(&fr["mean_abs_error"]) < f(&fr["prior_mean_abs_error"]) / 3.0, "{fr}");
    for name in [
        "metrics.json",
        "map.mlmap",
        "semantic.png",
        "traversability.png",
        "semantic_traversability.png",
        "traversability_variance.png",
        "semantic_traversability_variance.png",
        "friction.png",
        "truth_semantic.png",
        "truth_traversability.png",
        "truth_friction.png",
    ] {
        assert!(dir.path().join(name).is_file(), "{name} missing");
    }
    let saved: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("metrics.json")).unwrap()).unwrap();
    assert_eq!(saved["segmentation"], m["segmentation"]);
}

#[test]
fn same_seed_gives_byte_identical_maps_with_any_thread_count() {
    let run = |threads: usize| {
        let dir = tempfile::tempdir().unwrap();
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| mlmap_cli::demo::run(dir.path(), &["scan_num=5".into()]).unwrap());
        std::fs::read(dir.path().join("map.mlmap")).unwrap()
    };
    let one = run(1);
    assert!(one == run(2), "1 vs 2 threads differ");
    assert!(one == run(1), "two runs with the same seed differ");
    let dir = tempfile::tempdir().unwrap();
    let other = mlmap_cli::demo::run(dir.path(), &["scan_num=5".into(), "seed=99".into()]).unwrap();
    assert!(file::to_bytes(&other.map).unwrap() != one, "the seed has no effect");
}
