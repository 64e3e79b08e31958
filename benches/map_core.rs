//! Criterion benchmarks of one scan's preparation and layer updates on
//! SemanticKITTI 08 (`../shared/data`), for the configurations of
//! `docs/benchmarks.md`: preparation, the first layer's plan (pair generation
//! and grouping) and the layer updates. Run: `cargo bench --bench map_core [-- FILTER]`.
//!
//! Each update runs on a copy of a map that already holds the first scans,
//! as in the steady state of `mlmap bench`.

use std::path::{Path, PathBuf};

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use mlmap::{config, dataset, setup};
use mlmap_core::{prepare, Map, Plan, PreparedScan, Scan, Support};

const WARM_SCANS: usize = 4;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

/// The benchmark's configuration, its first scans prepared, and the next scan.
struct Case {
    config: config::RawConfig,
    warm: Vec<PreparedScan>,
    scan: Scan,
}

fn setup_case(method: &str, dataset: &str, sets: &[&str]) -> Option<Case> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let config = config::load(Some(&repo().join(method)), Some(&repo().join(dataset)), &sets).ok()?;
    let source = dataset::open(&config).ok()?;
    let map = setup::new_map(&config).expect("benchmark configuration builds a map");
    let warm = (0..WARM_SCANS)
        .map(|i| prepare(&source.scan(i).expect("scan reads"), i as u64, &map.params().prepare, map.geometry()))
        .collect::<Result<_, _>>()
        .expect("scans prepare");
    Some(Case { config, warm, scan: source.scan(WARM_SCANS).expect("scan reads") })
}

impl Case {
    fn warm_map(&self) -> Map {
        let mut map = setup::new_map(&self.config).expect("map");
        for p in &self.warm {
            map.insert_prepared(p).expect("scan inserts");
        }
        map
    }
}

fn bench_case(c: &mut Criterion, name: &str, method: &str, dataset: &str, sets: &[&str]) {
    let Some(case) = setup_case(method, dataset, sets) else {
        eprintln!("skipping {name}: ../shared/data/semantickitti is not here");
        return;
    };
    let map = case.warm_map();
    let prepared = prepare(&case.scan, map.scans(), &map.params().prepare, map.geometry()).expect("prepares");
    let mut group = c.benchmark_group(name);
    group.sample_size(20);
    group.bench_function("prepare", |b| {
        b.iter(|| prepare(&case.scan, map.scans(), &map.params().prepare, map.geometry()).expect("prepares"))
    });
    // Pair generation and grouping for the semantic layer's training points
    // (in-range hits and free samples), into a copy of the warm grid.
    let positions: Vec<[f32; 3]> =
        prepared.in_range_hits().map(|i| prepared.hits.positions[i]).chain(prepared.free.iter().copied()).collect();
    let (table, support) = (map.kernel_table(), Support::from(map.params().compat()));
    let (_, grid) = map.layers().next().expect("a layer");
    group.bench_function("plan", |b| {
        b.iter_batched(
            || grid.clone(),
            |mut g| {
                let plan = Plan::new(&mut g, map.geometry(), table, support, &positions);
                (g, plan)
            },
            BatchSize::LargeInput,
        )
    });
    group.bench_function("layers", |b| {
        b.iter_batched(
            || case.warm_map(),
            |mut m| {
                m.insert_prepared(&prepared).expect("inserts");
                m
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

fn map_core(c: &mut Criterion) {
    let kitti = "config/datasets/semantickitti.yaml";
    bench_case(c, "sbki_exact", "config/methods/semantic_bki.yaml", kitti, &["compat=exact"]);
    let mlm = ["resolution=0.1", "free_resolution=10", "max_range=15", "prior=0.001"];
    bench_case(c, "mlm_semantic", "config/methods/bgkoctomap.yaml", kitti, &mlm);
    bench_case(c, "multilayer", "config/methods/bgkoctomap.yaml", "config/datasets/semantickitti_multilayer.yaml", &[]);
}

criterion_group!(benches, map_core);
criterion_main!(benches);
