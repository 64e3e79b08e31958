//! `compat: la3dm` reproduces the original C++ numbers measured on the shared
//! data (../shared/spec/reference-behaviour.md §1.10 and
//! reference-benchmarks.md §2, §6): counts within 0.5 %, probabilities within 1e-3.

mod common;

use common::{config, map_dataset, shared_data, within};
use mlmap::core::{CellState, Map};

fn probabilities(map: &Map, p: [f64; 3]) -> (CellState, Vec<f32>) {
    let v = map.layer_value_at("semantic", p).unwrap().unwrap();
    (v.state, v.probabilities.unwrap_or_default())
}

#[test]
fn toy_semantic_map_matches_the_original() {
    if shared_data("la3dm-sim/sim_unstructured_annotated").is_none() {
        return;
    }
    let map = map_dataset(&config("semantic_bki.yaml", "sim_unstructured_annotated.yaml", &["compat=la3dm"]));
    let s = mlmap_cli::summary::summarize(&map, None);
    assert_eq!((s.blocks, s.cells), (3_374, 215_936));
    assert!(within(s.states.occupied as f64, 52_064.0, 0.005), "occupied {}", s.states.occupied);
    for (class, want) in [(1u32, 13_353.0), (2, 24_162.0), (3, 14_549.0)] {
        let got = s.classes[&class] as f64;
        assert!(within(got, want, 0.005), "class {class}: {got} vs {want}");
    }
    let (state, p) = probabilities(&map, [1.45, 1.45, 0.25]);
    assert_eq!(state, CellState::Occupied);
    for (got, want) in p.iter().zip([0.00472, 3.03e-5, 3.03e-5, 0.99522]) {
        assert!((*got as f64 - want).abs() < 1e-3, "{p:?}");
    }
    let (state, p) = probabilities(&map, [0.95, 0.95, 0.05]);
    assert_eq!(state, CellState::Free);
    assert!((p[0] as f64 - 0.99983).abs() < 1e-3);
    // A cell without evidence in an allocated block: FREE with a uniform distribution (quirk §9.4).
    let (state, p) = probabilities(&map, [4.05, 2.05, 0.55]);
    assert_eq!(state, CellState::Free);
    assert!(p.iter().all(|&x| (x - 0.25).abs() < 1e-6));
}

#[test]
fn semantickitti_s_bki_map_matches_the_original() {
    if shared_data("semantickitti/sequences/08").is_none() {
        return;
    }
    let map = map_dataset(&config("semantic_bki.yaml", "semantickitti.yaml", &["compat=la3dm"]));
    let s = mlmap_cli::summary::summarize(&map, None);
    assert_eq!((s.blocks, s.cells), (32_784, 2_098_176));
    assert!(within(s.states.occupied as f64, 193_305.0, 0.005), "occupied {}", s.states.occupied);
    assert_eq!(s.states.unknown, 0);
    let want =
        [0, 5026, 466, 52, 370, 653, 274, 3, 0, 15186, 1425, 15646, 5826, 16482, 3970, 51705, 20638, 49489, 4543, 1551];
    for (c, &w) in want.iter().enumerate().skip(1) {
        let got = s.classes.get(&(c as u32)).copied().unwrap_or(0) as f64;
        assert!((got - w as f64).abs() <= (0.005 * w as f64).max(3.0), "class {c}: {got} vs {w}");
    }
    // Probe cells of reference-benchmarks.md §6: argmax and its probability.
    let probes = [
        ([-5.844260, -2.746493, 61.719707], 18, 0.99372),
        ([-43.177162, 0.811517, -13.485388], 15, 0.99948),
        ([-11.756261, 0.810401, -8.600660], 15, 0.75459),
        ([-4.285504, 2.483299, -23.955479], 11, 0.99805),
        ([-5.405665, 2.363751, -16.194851], 11, 0.99701),
        ([-6.798312, 2.210716, -9.075199], 11, 0.81254),
        ([-3.935799, 2.208367, -7.922427], 11, 0.96955),
        ([2.957083, 1.444155, 3.819288], 10, 0.59807),
        ([-4.314167, 1.895062, 0.924987], 11, 0.92236),
    ];
    for (p, class, prob) in probes {
        let v = map.layer_value_at("semantic", p).unwrap().unwrap();
        assert_eq!(v.state, CellState::Occupied, "{p:?}");
        assert_eq!(v.class, Some(class), "{p:?}");
        assert!((v.p.unwrap() as f64 - prob).abs() < 1e-3, "{p:?}: {:?} vs {prob}", v.p);
    }
}

/// reference-behaviour.md §1.10: the toy map with the toy class sets ({1} vs
/// {2, 3}) and the coupling on. The draws are random in the original (two runs:
/// 11,585 / 129 / 118 and 11,615 / 178 / 98 class-1/2/3 cells with P(trav) > 0.5).
#[test]
fn toy_coupling_matches_the_original_statistically() {
    if shared_data("la3dm-sim/sim_unstructured_annotated").is_none() {
        return;
    }
    let layers = "layers=[{type: semantic}, {type: traversability, name: trav, prior_A: 0.001, prior_B: 0.001, \
                  sources: [{source: semantic, traversable: [1], untraversable: [2, 3]}]}]";
    let map = map_dataset(&config("semantic_bki.yaml", "sim_unstructured_annotated.yaml", &["compat=la3dm", layers]));
    let (sem, sg) = map.layer("semantic").unwrap();
    let (trav, tg) = map.layer("trav").unwrap();
    let mut traversable = [0usize; 4];
    for (key, data) in sg.iter() {
        for (i, s) in data.cells().enumerate() {
            let v = sem.value(Some(&s));
            if v.state != CellState::Occupied {
                continue;
            }
            if trav.value(tg.cell(key, i).as_deref()).p.is_some_and(|p| p > 0.5) {
                traversable[v.class.unwrap() as usize] += 1;
            }
        }
    }
    eprintln!("class 1/2/3 cells with P(trav) > 0.5: {traversable:?}");
    assert!((11_300..=11_900).contains(&traversable[1]), "{traversable:?}");
    assert!(traversable[2] < 400 && traversable[3] < 400, "{traversable:?}");
}
