//! Layer plugins working together through the orchestrator, on small scans
//! whose posteriors have closed forms.

use mlmap::core::TRAVERSABILITY;
use mlmap::core::{
    Compat, Geometry, KernelForm, KernelTable, Layer, Map, MapParams, PrepareParams, Scan, SparseKernel,
};
use mlmap::gaussian::{GaussianLayer, GaussianParams};
use mlmap::semantic::{SemanticLayer, SemanticParams};
use mlmap::traversability::{Coupling, Source, TraversabilityLayer, TraversabilityParams};

fn params(compat: Compat) -> MapParams {
    MapParams {
        geometry: Geometry::new(0.1, 3).unwrap(),
        kernel: SparseKernel::new(1.0, 0.3).unwrap(),
        prepare: PrepareParams {
            ds_resolution: -1.0,
            free_resolution: 100.0,
            max_range: -1.0,
            compat,
            free_space: Default::default(),
        },
        seed: 5,
    }
}

fn patch(n: usize, z: f32) -> Vec<[f32; 3]> {
    (0..n).map(|i| [0.03 * (i % 10) as f32, 0.03 * (i / 10) as f32, z]).collect()
}

#[test]
fn gaussian_layer_matches_the_closed_form() {
    let p = GaussianParams { field: "friction".into(), mu0: 0.5, lambda: 2.0, sigma2: 0.01 };
    let layer = GaussianLayer::new("friction", p.clone(), Compat::Exact).unwrap();
    let mut map = Map::new(params(Compat::Exact), vec![Box::new(layer) as Box<dyn Layer>]).unwrap();
    let pts = patch(30, 0.0);
    let values: Vec<f32> = (0..pts.len()).map(|i| 0.2 + 0.01 * i as f32).collect();
    let mut scan = Scan::in_map_frame(pts.clone(), [0.0, 0.0, 1.0]);
    scan.fields.insert("friction".into(), values.clone());
    map.insert(&scan).unwrap();

    let table = KernelTable::new(&params(Compat::Exact).kernel, KernelForm::Exact);
    let q = [0.15f64, 0.05, 0.05];
    let (mut w, mut s) = (0.0f64, 0.0f64);
    for (pt, f) in pts.iter().zip(&values) {
        let d2 = (0..3).map(|a| (pt[a] as f64 - q[a]).powi(2)).sum::<f64>();
        let k = table.at_sq(d2 as f32) as f64;
        w += k;
        s += k * *f as f64;
    }
    let want_mean = (p.lambda as f64 * p.mu0 as f64 + s) / (p.lambda as f64 + w);
    let want_var = p.sigma2 as f64 / (p.lambda as f64 + w);
    let v = map.layer_value_at("friction", q).unwrap().unwrap();
    assert!((v.p.unwrap() as f64 - want_mean).abs() < 1e-4, "{v:?} vs {want_mean}");
    assert!((v.variance.unwrap() as f64 - want_var).abs() < 1e-6);
    // Many consistent measurements pull the mean to the measured value.
    for _ in 0..50 {
        let mut scan = Scan::in_map_frame(pts.clone(), [0.0, 0.0, 1.0]);
        scan.fields.insert("friction".into(), vec![0.8; pts.len()]);
        map.insert(&scan).unwrap();
    }
    let v = map.layer_value_at("friction", q).unwrap().unwrap();
    assert!((v.p.unwrap() - 0.8).abs() < 0.02, "{v:?}");
}

/// A semantic layer of 4 classes (road 1, wall 2 and 3 in the tests' class sets).
fn four_class_semantic() -> SemanticLayer {
    SemanticLayer::new("semantic", SemanticParams { num_class: 4, prior: 0.001, class_names: vec![] }, Compat::Exact)
        .unwrap()
}

fn coupled_map(coupling: Coupling) -> Map {
    let semantic = four_class_semantic();
    let source =
        Source::Semantic { layer: "semantic".into(), traversable: vec![1], untraversable: vec![2, 3], coupling };
    let coupled = TraversabilityParams { prior_a: 0.001, prior_b: 0.001, sources: vec![source] };
    let network = TraversabilityParams { prior_a: 0.001, prior_b: 0.001, sources: vec![Source::Network] };
    // Listed before the layer it reads: the orchestrator reorders.
    let layers: Vec<Box<dyn Layer>> = vec![
        Box::new(TraversabilityLayer::new("semantic_traversability", coupled, Compat::Exact).unwrap()),
        Box::new(semantic),
        Box::new(TraversabilityLayer::new("traversability", network, Compat::Exact).unwrap()),
    ];
    Map::new(params(Compat::Exact), layers).unwrap()
}

fn road_and_wall() -> Scan {
    let mut pts = patch(100, 0.0);
    pts.extend(patch(100, 2.0));
    let mut scan = Scan::in_map_frame(pts, [0.0, 0.0, 1.0]);
    scan.labels = Some((0..200).map(|i| if i < 100 { 1 } else { 2 }).collect());
    // The network calls 30 % of the road untraversable.
    scan.set_field(
        TRAVERSABILITY,
        Some(
            (0..200)
                .map(|i| {
                    if i < 100 {
                        if i % 10 < 3 {
                            0.0
                        } else {
                            1.0
                        }
                    } else {
                        0.0
                    }
                })
                .collect(),
        ),
    );

    scan
}

#[test]
fn semantic_coupling_follows_the_semantic_posterior() {
    for coupling in [Coupling::Sample, Coupling::Expected] {
        let mut map = coupled_map(coupling);
        assert_eq!(map.layer_names(), vec!["semantic", "semantic_traversability", "traversability"]);
        for _ in 0..3 {
            map.insert(&road_and_wall()).unwrap();
        }
        let road = map.layer_value_at("semantic_traversability", [0.15, 0.15, 0.05]).unwrap().unwrap();
        let wall = map.layer_value_at("semantic_traversability", [0.15, 0.15, 2.05]).unwrap().unwrap();
        let network = map.layer_value_at("traversability", [0.15, 0.15, 0.05]).unwrap().unwrap();
        assert!(road.p.unwrap() > 0.95, "{coupling:?}: road {road:?}");
        assert!(wall.p.unwrap() < 0.05, "{coupling:?}: wall {wall:?}");
        // The network alone keeps its errors; the semantic posterior overrules them.
        assert!(network.p.unwrap() < 0.9 && network.p.unwrap() < road.p.unwrap(), "{network:?}");
    }
}

#[test]
fn sampled_coupling_depends_on_the_seed_only() {
    let run = |seed: u64, threads: usize| {
        let mut p = params(Compat::Exact);
        p.seed = seed;
        let mut m = Map::new(p, coupled_layers()).unwrap();
        let mut scan = road_and_wall();
        // Ambiguous cells: road and wall labels interleaved.
        scan.labels = Some((0..200).map(|i| if i % 2 == 0 { 1 } else { 2 }).collect());
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| m.insert(&scan).unwrap());
        mlmap::core::file::to_bytes(&m).unwrap()
    };
    assert_eq!(run(1, 1), run(1, 2));
    assert_ne!(run(1, 1), run(2, 1));
}

fn coupled_layers() -> Vec<Box<dyn Layer>> {
    let semantic = four_class_semantic();
    let source = Source::Semantic {
        layer: "semantic".into(),
        traversable: vec![1],
        untraversable: vec![2, 3],
        coupling: Coupling::Sample,
    };
    let coupled = TraversabilityParams { prior_a: 0.001, prior_b: 0.001, sources: vec![source] };
    vec![
        Box::new(semantic),
        Box::new(TraversabilityLayer::new("semantic_traversability", coupled, Compat::Exact).unwrap()),
    ]
}

#[test]
fn a_gaussian_layer_feeds_traversability_through_its_interval_probability() {
    let friction = GaussianLayer::new(
        "friction",
        GaussianParams { field: "friction".into(), mu0: 0.5, lambda: 0.1, sigma2: 0.0025 },
        Compat::Exact,
    )
    .unwrap();
    let source = Source::Gaussian { layer: "friction".into(), low: 0.4, high: 10.0, coupling: Coupling::Expected };
    let trav = TraversabilityLayer::new(
        "friction_traversability",
        TraversabilityParams { prior_a: 0.001, prior_b: 0.001, sources: vec![source] },
        Compat::Exact,
    )
    .unwrap();
    let mut map = Map::new(params(Compat::Exact), vec![Box::new(trav), Box::new(friction)]).unwrap();
    // Grippy ground (0.8) at z = 0, slippery ground (0.1) at z = 2.
    let mut pts = patch(100, 0.0);
    pts.extend(patch(100, 2.0));
    let mut scan = Scan::in_map_frame(pts, [0.0, 0.0, 1.0]);
    scan.fields.insert("friction".into(), (0..200).map(|i| if i < 100 { 0.8 } else { 0.1 }).collect());
    for _ in 0..3 {
        map.insert(&scan).unwrap();
    }
    let grippy = map.layer_value_at("friction_traversability", [0.15, 0.15, 0.05]).unwrap().unwrap();
    let slippery = map.layer_value_at("friction_traversability", [0.15, 0.15, 2.05]).unwrap().unwrap();
    assert!(grippy.p.unwrap() > 0.95, "{grippy:?}");
    assert!(slippery.p.unwrap() < 0.05, "{slippery:?}");
}

/// Network-only traversability beside network + semantic with `coupling`.
fn confidence_map(coupling: Coupling) -> Map {
    let semantic = four_class_semantic();
    let source =
        Source::Semantic { layer: "semantic".into(), traversable: vec![1], untraversable: vec![2, 3], coupling };
    let coupled = TraversabilityParams { prior_a: 0.001, prior_b: 0.001, sources: vec![Source::Network, source] };
    let network = TraversabilityParams { prior_a: 0.001, prior_b: 0.001, sources: vec![Source::Network] };
    let layers: Vec<Box<dyn Layer>> = vec![
        Box::new(semantic),
        Box::new(TraversabilityLayer::new("traversability", network, Compat::Exact).unwrap()),
        Box::new(TraversabilityLayer::new("semantic_traversability", coupled, Compat::Exact).unwrap()),
    ];
    Map::new(params(Compat::Exact), layers).unwrap()
}

#[test]
fn confidence_coupling_weighs_the_semantics_by_their_certainty() {
    let road = [0.15, 0.15, 0.05];
    let value = |map: &Map, layer: &str| map.layer_value_at(layer, road).unwrap().unwrap().p.unwrap();
    let coupling = Coupling::Confidence { floor: 0.6 };
    // Certain semantics (every road point labelled road) overrule the network's 30 % errors.
    let mut sure = confidence_map(coupling);
    for _ in 0..3 {
        sure.insert(&road_and_wall()).unwrap();
    }
    let mut full = confidence_map(Coupling::Expected);
    for _ in 0..3 {
        full.insert(&road_and_wall()).unwrap();
    }
    let (coupled, network) = (value(&sure, "semantic_traversability"), value(&sure, "traversability"));
    assert!(coupled > network + 0.05, "coupled {coupled}, network {network}");
    // ... at nearly full weight: as the expected coupling, within the prior's share of the mass.
    assert!((coupled - value(&full, "semantic_traversability")).abs() < 1e-3);
    // Split semantics (every road point twice, once labelled road and once
    // wall: winning mass 0.5, below the floor) add nothing: the coupled layer
    // is the network's.
    let mut split = confidence_map(coupling);
    let mut pts = patch(100, 0.0);
    pts.extend(patch(100, 0.0));
    let mut scan = Scan::in_map_frame(pts, [0.0, 0.0, 1.0]);
    scan.labels = Some((0..200).map(|i| 1 + (i / 100) as u32).collect());
    scan.set_field(TRAVERSABILITY, Some((0..200).map(|i| if i % 10 < 3 { 0.0 } else { 1.0 }).collect()));
    for _ in 0..3 {
        split.insert(&scan).unwrap();
    }
    assert_eq!(value(&split, "semantic_traversability"), value(&split, "traversability"));
    // The expected coupling takes the same split semantics at full weight.
    let mut expected = confidence_map(Coupling::Expected);
    for _ in 0..3 {
        expected.insert(&scan).unwrap();
    }
    assert_ne!(value(&expected, "semantic_traversability"), value(&expected, "traversability"));
}

#[test]
fn confidence_weights_rise_from_the_floor_to_one() {
    let c = Coupling::Confidence { floor: 0.6 };
    assert_eq!((c.weight(0.5), c.weight(0.6), c.weight(0.8), c.weight(1.0)), (0.0, 0.0, 0.5, 1.0));
    assert_eq!((Coupling::Sample.weight(0.1), Coupling::Expected.weight(0.1)), (1.0, 1.0));
}

#[test]
fn confidence_coupling_is_configured_with_a_floor_and_checked() {
    let cfg = |source: &str, compat: &str| {
        let mut c = mlmap::config::RawConfig::default();
        let text = format!(
            "resolution: 0.1\nnum_class: 4\ncompat: {compat}\nlayers:\n  - type: semantic\n  - type: traversability\n    sources:\n      - network\n      - {source}\n"
        );
        c.load_str(&text, "test.yaml").unwrap();
        mlmap::setup::new_map(&c)
    };
    let classes = "source: semantic, traversable: [1], untraversable: [2, 3]";
    let map = cfg(&format!("{{{classes}, coupling: confidence, certainty_floor: 0.7}}"), "exact").unwrap();
    let (layer, _) = map.layer("traversability").unwrap();
    let floor = layer.params()["sources"][1]["coupling"]["confidence"]["floor"].as_f64().unwrap();
    assert!((floor - 0.7).abs() < 1e-6, "{}", layer.params());
    let error = |source: String, compat: &str| cfg(&source, compat).err().expect("refused").to_string();
    assert!(error(format!("{{{classes}, certainty_floor: 0.7}}"), "exact").contains("certainty_floor"));
    assert!(error(format!("{{{classes}, coupling: confidence, certainty_floor: 1.0}}"), "exact").contains("[0, 1)"));
    assert!(error(format!("{{{classes}, coupling: confidence}}"), "la3dm").contains("compat: exact"));
    assert!(error(format!("{{{classes}, coupling: sure}}"), "exact").contains("confidence"));
}
