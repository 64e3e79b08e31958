//! Real data: SemanticKITTI 08 (10 scans, network predictions as input) with
//! the S-BKI settings. The map must beat the single-scan input on the point
//! protocol in both modes, and `exact` must be at least as good as `la3dm`
//! (reference-benchmarks.md §5: input 38.00, original map 40.07).

mod common;

use common::{config, map_dataset, shared_data};

#[test]
fn mapping_beats_the_input_in_both_modes() {
    if shared_data("semantickitti/sequences/08").is_none() {
        return;
    }
    let mut scores = Vec::new();
    for compat in ["compat=exact", "compat=la3dm"] {
        let cfg = config("semantic_bki.yaml", "semantickitti.yaml", &[compat]);
        let map = map_dataset(&cfg);
        let source = mlmap::dataset::open(&cfg).unwrap();
        let e = mlmap_cli::eval::eval_points(&map, "semantic", source.as_ref(), &[]).unwrap();
        eprintln!("{compat}: input {:.3}  map {:.3}", e.input_miou, e.map_miou);
        assert!((e.input_miou - 38.00).abs() < 0.01, "input mIoU {}", e.input_miou);
        assert_eq!(e.points, 1_149_671);
        assert_eq!(e.classes_present, 15);
        assert!(e.map_miou > e.input_miou, "{compat}: {} <= {}", e.map_miou, e.input_miou);
        scores.push(e.map_miou);
    }
    assert!(scores[0] >= scores[1], "exact {} < la3dm {}", scores[0], scores[1]);
    // The original C++ gives 40.07; same algorithm, so la3dm lands within the lattice noise.
    assert!((scores[1] - 40.07).abs() < 0.6, "la3dm {}", scores[1]);
}
