//! A layer kind that only its own code and the registry know: built from a
//! configuration, saved and loaded, exported to PLY and drawn as markers,
//! with no change to mlmap's exports, files or drawings.

use mlmap::config::RawConfig;
use mlmap::layers::{saved_params, LayerKind, Registry};
use mlmap_core::{
    CellKind, CellState, CellValue, Compat, Folds, Layer, Posterior, PreparedScan, Result, Scan, Support, UpdateContext,
};
use mlmap_io::export::{export, ExportOptions, Format};
use mlmap_nodes::drawings::{draw, plan, Drawing};
use mlmap_nodes::markers::{cube_count, marker_array};

/// Kernel-weighted hit density: channel 0 is `Σk` of the in-range hits.
struct HitDensity {
    name: String,
}

impl Layer for HitDensity {
    fn name(&self) -> &str {
        &self.name
    }
    fn kind(&self) -> &'static str {
        "hit_density"
    }
    fn cell_kind(&self) -> CellKind {
        CellKind::ScalarField { field: "hits".into() }
    }
    fn channels(&self) -> usize {
        1
    }
    fn check(&self, _: &PreparedScan, _: Compat) -> Result<()> {
        Ok(())
    }
    fn update(&self, ctx: &UpdateContext, folds: &mut Folds) -> Result<()> {
        let positions = ctx.scan.in_range_hits().map(|i| ctx.scan.hits.positions[i]).collect();
        folds.add(Support::from(ctx.compat), positions, |_| [(0, 1.0)]);
        Ok(())
    }
    fn posterior<'s>(&self, stats: &'s [f32]) -> Posterior<'s> {
        Posterior::Gaussian { mean: stats[0], variance: 1.0 / (1.0 + stats[0]) }
    }
    fn value(&self, stats: Option<&[f32]>) -> CellValue {
        match stats {
            Some(s) if s[0] > 0.0 => CellValue {
                state: CellState::Observed,
                class: None,
                probabilities: None,
                p: Some(s[0]),
                variance: Some(1.0 / (1.0 + s[0])),
            },
            _ => CellValue::unknown(),
        }
    }
    fn params(&self) -> serde_json::Value {
        serde_json::json!({})
    }
}

fn registry() -> Registry {
    let mut registry = Registry::builtin();
    registry
        .register(LayerKind {
            name: "hit_density",
            keys: &[],
            from_config: |get| Ok(Box::new(HitDensity { name: get.name.clone() })),
            from_header: |h, _| {
                let _: serde_json::Value = saved_params(h)?;
                Ok(Box::new(HitDensity { name: h.name.clone() }))
            },
        })
        .expect("a new kind");
    registry
}

fn config() -> RawConfig {
    let mut cfg = RawConfig::default();
    cfg.load_str(
        "resolution: 0.2\nell: 0.3\nfree_resolution: 100\nlayers:\n  - {type: hit_density, name: density}\n",
        "toy config",
    )
    .expect("config");
    cfg
}

/// A small wall of hits at x = 2 seen from the origin.
fn wall() -> Scan {
    let points = (0..20).flat_map(|i| (0..10).map(move |j| [2.0, -1.0 + i as f32 * 0.1, j as f32 * 0.1])).collect();
    Scan::in_map_frame(points, [0.0, 0.0, 0.5])
}

#[test]
fn a_registered_kind_maps_saves_exports_and_draws() {
    let registry = registry();
    let mut map = mlmap::setup::new_map_with(&config(), &registry).expect("map of the new kind");
    map.insert(&wall()).expect("insert");
    let (layer, grid) = map.layer("density").expect("layer");
    let known = mlmap_io::export::known_cells(&map, layer, grid);
    assert!(known.len() > 50, "{} known cells", known.len());
    assert!(known.iter().all(|(_, v)| v.p.unwrap() > 0.0));

    // Saved and loaded through the registry; without it the kind is named in the error.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("toy.mlmap");
    mlmap::setup::save_map(&map, &file).unwrap();
    let back = mlmap::setup::load_map_with(&file, &registry).expect("load with the registry");
    assert_eq!(
        mlmap_io::export::known_cells(&back, back.layer("density").unwrap().0, back.layer("density").unwrap().1),
        known
    );
    let err = mlmap::setup::load_map(&file).err().expect("built-in registry lacks the kind").to_string();
    assert!(err.contains("hit_density"), "{err}");

    // PLY: the scalar-field properties, one vertex per known cell.
    let ply = dir.path().join("toy.ply");
    let report = export(&map, Format::Ply, &ExportOptions::default(), &ply).expect("PLY export");
    assert_eq!(report.items, known.len());
    let bytes = std::fs::read(&ply).unwrap();
    let end = bytes.windows(11).position(|w| w == b"end_header\n").expect("PLY header");
    let header = String::from_utf8_lossy(&bytes[..end]);
    assert!(header.contains(&format!("element vertex {}", known.len())), "{header}");
    assert!(header.contains("property float density_mean\nproperty float density_var\n"), "{header}");
    assert!(header.contains("comment layer density hit_density"), "{header}");
    assert_eq!(bytes.len() - end - 11, known.len() * 4 * (3 + 2), "x y z mean var per vertex");

    // Markers: a field drawing and a variance drawing, every known cell a cube.
    let topics = plan(&map, &config());
    let drawings: Vec<(&str, &Drawing)> = topics.iter().map(|t| (t.topic.as_str(), &t.drawing)).collect();
    assert!(matches!(drawings[..], [("/density_map", Drawing::Field), ("~density_variance_map", Drawing::Variance)]));
    for t in &topics {
        let cubes = draw(&t.drawing, &map, layer, (0.0, 0.0));
        assert_eq!(cubes.len(), known.len(), "{}", t.topic);
        let array = marker_array(&cubes, 0.2, "map", rosrust::Time::default());
        assert_eq!(cube_count(&array), known.len());
        if matches!(t.drawing, Drawing::Field) {
            // Jet over the density's range: the sparsest cells blue, the densest red.
            let colours = &array.markers[0].colors;
            assert!(colours.iter().any(|c| c.b > 0.5) && colours.iter().any(|c| c.r > 0.5));
        }
    }
}
