//! Bounded memory (`memory_radius`): blocks beyond the radius leave RAM and
//! come back when the sensor returns; the saved map is the unbounded run's,
//! byte for byte. On a short drive along the synthetic street, there and back.

mod common;

use common::config;
use mlmap::core::{file, Evicted, Map, Scan};

/// 24 frames 2.5 m apart along a 60 m street, then the same frames back.
fn drive(sets: &[&str]) -> (mlmap::config::RawConfig, Vec<Scan>) {
    let mut all = vec![
        "synthetic.size=[60.0, 48.0]",
        "synthetic.scans=24",
        "scan_num=24",
        "synthetic.lidar.beams=16",
        "synthetic.lidar.azimuth_steps=256",
        "max_range=12",
    ];
    all.extend_from_slice(sets);
    let cfg = config("multilayer.yaml", "synthetic.yaml", &all);
    let source = mlmap::dataset::open(&cfg).unwrap();
    let mut scans: Vec<Scan> = (0..source.len()).map(|i| source.scan(i).unwrap()).collect();
    let back: Vec<Scan> = scans.iter().rev().cloned().collect();
    scans.extend(back);
    (cfg, scans)
}

fn blocks(map: &Map) -> usize {
    map.layers().map(|(_, g)| g.len()).sum()
}

#[test]
fn a_bounded_map_saves_the_unbounded_maps_bytes_and_holds_less() {
    for dense in [false, true] {
        let sets: &[&str] = if dense { &["free_space=dense"] } else { &[] };
        let (cfg, scans) = drive(sets);
        let mut unbounded = mlmap::setup::new_map(&cfg).unwrap();
        let mut most_unbounded = 0;
        for s in &scans {
            unbounded.insert(s).unwrap();
            most_unbounded = most_unbounded.max(blocks(&unbounded));
        }
        let dir = tempfile::tempdir().unwrap();
        let mut bounded = mlmap::setup::new_map(&cfg).unwrap();
        let reach = bounded.scan_reach().unwrap();
        bounded.bound_memory(mlmap::core::Spill::new(reach + 1.0, Evicted::Spill, dir.path()).unwrap()).unwrap();
        let mut most = 0;
        for s in &scans {
            bounded.insert(s).unwrap();
            most = most.max(blocks(&bounded));
        }
        let moves = bounded.spill().unwrap().moves();
        assert!(moves.evicted > 1000 && moves.restored > 1000, "dense {dense}: {moves:?}");
        assert!(most * 2 < most_unbounded, "dense {dense}: at most {most} blocks in RAM against {most_unbounded}");
        let path = dir.path().join("bounded.mlmap");
        mlmap::setup::save_map(&bounded, &path).unwrap();
        assert!(
            std::fs::read(&path).unwrap() == file::to_bytes(&unbounded).unwrap(),
            "dense {dense}: saved maps differ"
        );
        // Queries see spilled blocks: the middle of the street is far from both ends.
        let middle = scans[12].origin;
        let at = |m: &Map| m.value_at([middle[0], middle[1], middle[2] - 1.0]).unwrap();
        let cell = bounded.geometry().cell_of([middle[0], middle[1], middle[2] - 1.0]).unwrap();
        let key = bounded.geometry().locate(cell).0.key();
        assert!(bounded.spill().unwrap().holds(0, key), "dense {dense}: the middle's block is in RAM");
        assert_eq!(at(&bounded), at(&unbounded));
        assert_eq!(at(&mlmap::setup::load_map(&path).unwrap()), at(&unbounded));
        // A reset forgets the spilled blocks too.
        bounded.reset();
        assert!(file::to_bytes(&bounded).unwrap() == file::to_bytes(&mlmap::setup::new_map(&cfg).unwrap()).unwrap());
    }
}

#[test]
fn a_local_map_drops_what_it_leaves_behind() {
    let (cfg, scans) = drive(&["memory_radius=20", "memory_evicted=drop"]);
    let mut map = mlmap::setup::new_map(&cfg).unwrap();
    let dir = tempfile::tempdir().unwrap();
    mlmap::setup::bound_memory(&cfg, &mut map, dir.path()).unwrap();
    for s in &scans[..24] {
        map.insert(s).unwrap();
    }
    let last = scans[23].origin;
    let geometry = *map.geometry();
    for (_, grid) in map.layers() {
        for (key, _) in grid.iter() {
            let c = geometry.block_center(key.coord());
            let d = (0..3).map(|a| (c[a] - last[a]).powi(2)).sum::<f64>().sqrt();
            assert!(d <= 20.0 + 1e-9, "a block {d:.1} m from the sensor stayed");
        }
    }
    let (spilled, dropped) = map.spill().expect("memory_radius is set").counts();
    assert_eq!(spilled, 0);
    assert!(dropped > 1000, "{dropped} dropped");
    assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none(), "a local map writes no spill file");
}

#[test]
fn a_radius_short_of_a_scans_reach_or_without_max_range_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let refused = |sets: &[&str]| {
        let (cfg, _) = drive(sets);
        let mut map = mlmap::setup::new_map(&cfg).unwrap();
        mlmap::setup::bound_memory(&cfg, &mut map, dir.path()).unwrap_err().to_string()
    };
    let e = refused(&["memory_radius=5"]);
    assert!(e.contains("memory_radius") && e.contains("reach"), "{e}");
    assert!(refused(&["memory_radius=50", "max_range=-1"]).contains("max_range"));
    assert!(refused(&["memory_radius=50", "compat=la3dm"]).contains("compat: exact"));
    assert!(refused(&["memory_radius=50", "memory_evicted=later"]).contains("spill | drop"));
    let (cfg, _) = drive(&[]);
    let mut map = mlmap::setup::new_map(&cfg).unwrap();
    mlmap::setup::bound_memory(&cfg, &mut map, dir.path()).unwrap();
    assert!(map.spill().is_none());
}
