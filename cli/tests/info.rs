//! `mlmap info`'s per-layer statistics on a multilayer map of the synthetic world.

mod common;

use common::{config, map_dataset};

#[test]
fn per_layer_statistics_agree_with_the_state_counts_and_stay_in_range() {
    let map = map_dataset(&config("multilayer.yaml", "synthetic.yaml", &["scan_num=3"]));
    let summary = mlmap_cli::summary::summarize(&map, None);
    let stats = mlmap_cli::summary::layer_statistics(&map);
    assert_eq!(stats.len(), summary.layers.len());
    for (s, l) in stats.iter().zip(&summary.layers) {
        assert_eq!(s.name, l.name);
        let known: usize = l.states.iter().filter(|(k, _)| *k != "unknown").map(|(_, n)| n).sum();
        assert_eq!(s.known_cells as usize, known, "{}: {:?}", s.name, l.states);
        assert!(s.known_cells > 0, "{}", s.name);
        assert!(s.p_range[0] <= s.mean_p as f32 && s.mean_p as f32 <= s.p_range[1], "{s:?}");
        assert!(s.variance_range[0] >= 0.0 && s.variance_range[0] <= s.variance_range[1], "{s:?}");
        match s.kind.as_str() {
            "semantic" => {
                let classes = 14.0;
                assert!(s.p_range[0] >= 1.0 / classes - 1e-6 && s.p_range[1] <= 1.0, "{s:?}");
            }
            "gaussian" => assert!(s.p_range[0] >= 0.0 && s.p_range[1] <= 1.5, "friction coefficients: {s:?}"),
            _ => assert!(s.p_range[0] >= 0.0 && s.p_range[1] <= 1.0, "{s:?}"),
        }
    }
}
