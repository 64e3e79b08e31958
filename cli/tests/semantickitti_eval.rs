//! Real data: SemanticKITTI 08 (10 scans, network predictions as input) with
//! the S-BKI settings. The map must beat the single-scan input on the point
//! protocol in both modes, and `exact` must be at least as good as `la3dm`
//! (reference-benchmarks.md §5: input 38.00, original map 40.07). One mapping
//! pass gives the final and the online protocol.

mod common;

use common::{config, shared_data};
use mlmap_cli::eval::{self, PointOptions, Protocol};

#[test]
fn mapping_beats_the_input_in_both_modes() {
    if shared_data("semantickitti/sequences/08").is_none() {
        return;
    }
    let mut scores = Vec::new();
    for compat in ["compat=exact", "compat=la3dm"] {
        let cfg = config("semantic_bki.yaml", "semantickitti.yaml", &[compat]);
        let mut map = mlmap::setup::new_map(&cfg).unwrap();
        let source = mlmap::dataset::open(&cfg).unwrap();
        let opts = PointOptions::default();
        let e = eval::map_and_eval_source(&mut map, "semantic", source.as_ref(), &opts, Protocol::Both, || {}).unwrap();
        let (input, last, online) = (e.input.miou, e.final_map.unwrap().miou, e.online.unwrap());
        eprintln!(
            "{compat}: input {input:.3}  final {last:.3}  online {:.3} (mean of scans {:.3})",
            online.pooled.miou, online.mean_scan_miou
        );
        assert!((input - 38.00).abs() < 0.01, "input mIoU {input}");
        assert_eq!(e.points, 1_149_671);
        assert_eq!(e.classes_present, 15);
        assert!(last > input, "{compat}: {last} <= {input}");
        // Online, a scan's points meet a map of fewer scans.
        assert!(
            online.pooled.miou > input && online.pooled.miou < last + 1.0,
            "{compat}: online {}",
            online.pooled.miou
        );
        scores.push(last);
    }
    assert!(scores[0] >= scores[1], "exact {} < la3dm {}", scores[0], scores[1]);
    // The original C++ gives 40.07; same algorithm, so la3dm lands within the lattice noise.
    assert!((scores[1] - 40.07).abs() < 0.6, "la3dm {}", scores[1]);
}
