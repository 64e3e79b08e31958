//! A scan updates the layers that can use it: a labelled cloud the semantic
//! layer (and, through the coupling, what reads it), a traversability cloud
//! the traversability layers; the others are left alone, bit for bit. A scan
//! no layer can use is an error naming every layer's reason.

use mlmap::config::RawConfig;
use mlmap_core::{Map, Scan, Transform, TRAVERSABILITY};

fn map() -> Map {
    let mut cfg = RawConfig::default();
    cfg.load_str(
        "resolution: 0.2\nblock_depth: 3\nnum_class: 3\nell: 0.5\nfree_resolution: 100\nseed: 3\nlayers:\n\
         - {type: semantic}\n- {type: traversability, name: traversability, sources: [network]}\n\
         - {type: traversability, name: semantic_traversability, sources: [network, \
         {source: semantic, traversable: [1], untraversable: [2]}]}\n\
         - {type: gaussian, name: friction}\n",
        "test",
    )
    .unwrap();
    mlmap::setup::new_map(&cfg).unwrap()
}

/// A 2 m × 2 m floor patch; class 1 at x < 1, class 2 beyond.
fn patch() -> Scan {
    let points: Vec<[f32; 3]> = (0..400).map(|i| [(i % 20) as f32 * 0.1, (i / 20) as f32 * 0.1, 0.0]).collect();
    Scan { points, to_map: Transform::default(), origin: [1.0, 1.0, 1.5], ..Default::default() }
}

fn labelled() -> Scan {
    let mut s = patch();
    s.labels = Some(s.points.iter().map(|p| if p[0] < 1.0 { 1 } else { 2 }).collect());
    s
}

fn traversability_only() -> Scan {
    let mut s = patch();
    s.set_field(TRAVERSABILITY, Some(vec![1.0; s.points.len()]));
    s
}

/// Every cell statistic of a layer, in block order.
fn bits(map: &Map, layer: &str) -> Vec<u32> {
    let (_, grid) = map.layer(layer).unwrap();
    grid.sorted_keys()
        .into_iter()
        .flat_map(|k| grid.block(k).unwrap().cells().flatten().collect::<Vec<_>>())
        .map(f32::to_bits)
        .collect()
}

#[test]
fn each_scan_updates_the_layers_that_can_use_it() {
    let mut m = map();
    let report = m.insert(&labelled()).unwrap();
    let skipped: Vec<(&str, bool)> = report.layers.iter().map(|l| (l.name.as_str(), l.skipped.is_some())).collect();
    assert_eq!(
        skipped,
        [("semantic", false), ("traversability", true), ("semantic_traversability", false), ("friction", true)]
    );
    assert!(report.layers[1].skipped.as_deref().unwrap().contains("no `traversability` field"));
    assert!(report.layers[3].skipped.as_deref().unwrap().contains("`friction`"));
    assert!(bits(&m, "traversability").is_empty(), "a skipped layer has no evidence");
    assert!(!bits(&m, "semantic_traversability").is_empty(), "the coupling ran on the labelled cloud");
    assert!(!report.touched.is_empty());

    // The traversability cloud leaves the semantic layer alone; the coupled layer takes only
    // its network labels (the semantic layer holds no evidence of this scan to pass on).
    let semantic_before = bits(&m, "semantic");
    let report = m.insert(&traversability_only()).unwrap();
    assert_eq!(report.layers[0].skipped.as_deref(), Some("the scan has no per-point labels"));
    assert!(report.layers[1].skipped.is_none() && report.layers[2].skipped.is_none());
    assert_eq!(bits(&m, "semantic"), semantic_before);
    assert_eq!(m.scans(), 2);

    let mut only_network = map();
    only_network.insert(&traversability_only()).unwrap();
    assert_eq!(bits(&only_network, "traversability"), bits(&m, "traversability"));
}

#[test]
fn partial_scans_are_deterministic() {
    let run = || {
        let mut m = map();
        for s in [labelled(), traversability_only(), labelled()] {
            m.insert(&s).unwrap();
        }
        ["semantic", "traversability", "semantic_traversability"].map(|l| bits(&m, l))
    };
    assert_eq!(run(), run());
}

#[test]
fn a_scan_no_layer_can_use_is_an_error_naming_each_reason() {
    let mut m = map();
    let e = m.insert(&patch()).unwrap_err().to_string();
    for part in ["no layer can use it", "layer `semantic`", "per-point labels", "layer `friction`"] {
        assert!(e.contains(part), "{part} missing in: {e}");
    }
    assert_eq!(m.scans(), 0);
}
