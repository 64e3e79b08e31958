//! `Support::Exact` equals the brute-force double loop over (cell, point) pairs.

use std::collections::BTreeMap;

use mlmap_core::integrate::dist_sq;
use mlmap_core::{integrate, BlockKey, CellIndex, Geometry, KernelForm, KernelTable, LayerGrid, SparseKernel, Support};
use proptest::prelude::*;

fn brute_force(g: &Geometry, t: &KernelTable, pts: &[[f32; 3]], w: &[f32]) -> BTreeMap<(BlockKey, usize), [f32; 2]> {
    let ell = (t.support_sq() as f64).sqrt();
    let mut lo = [i32::MAX; 3];
    let mut hi = [i32::MIN; 3];
    for p in pts {
        for a in 0..3 {
            lo[a] = lo[a].min(((p[a] as f64 - ell) / g.resolution()).floor() as i32 - 2);
            hi[a] = hi[a].max(((p[a] as f64 + ell) / g.resolution()).floor() as i32 + 2);
        }
    }
    let mut out = BTreeMap::new();
    for z in lo[2]..=hi[2] {
        for y in lo[1]..=hi[1] {
            for x in lo[0]..=hi[0] {
                let c = [g.center_f32(x), g.center_f32(y), g.center_f32(z)];
                let mut s = [0.0f32; 2];
                let mut any = false;
                for (p, &wi) in pts.iter().zip(w) {
                    let k = t.at_sq(dist_sq(c[0] - p[0], c[1] - p[1], c[2] - p[2]));
                    if k > 0.0 {
                        s[0] += k;
                        s[1] += k * wi;
                        any = true;
                    }
                }
                if any {
                    let (b, i) = g.locate(CellIndex([x, y, z]));
                    out.insert((b.key(), i), s);
                }
            }
        }
    }
    out
}

fn sparse(
    g: &Geometry,
    t: &KernelTable,
    pts: &[[f32; 3]],
    w: &[f32],
) -> (LayerGrid, BTreeMap<(BlockKey, usize), [f32; 2]>) {
    let mut grid = LayerGrid::new(2, g.cells_per_block());
    integrate(&mut grid, g, t, Support::Exact, pts, |i| [(0, 1.0), (1, w[i])]);
    let mut out = BTreeMap::new();
    for (key, data) in grid.iter() {
        for (i, c) in data.cells().enumerate() {
            if c[0] > 0.0 {
                out.insert((key, i), [c[0], c[1]]);
            }
        }
    }
    (grid, out)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn exact_support_equals_brute_force(
        seed_pts in prop::collection::vec((-1.5f32..1.5, -1.5f32..1.5, -0.8f32..0.8, 0.0f32..1.0), 1..60),
        res in prop::sample::select(vec![0.1f64, 0.2, 0.3]),
        depth in 2u32..4,
        ell in prop::sample::select(vec![0.15f64, 0.3, 0.5]),
    ) {
        let g = Geometry::new(res, depth).unwrap();
        let t = KernelTable::new(&SparseKernel::new(10.0, ell).unwrap(), KernelForm::Exact);
        let pts: Vec<[f32; 3]> = seed_pts.iter().map(|&(x, y, z, _)| [x, y, z]).collect();
        let w: Vec<f32> = seed_pts.iter().map(|&(_, _, _, w)| w).collect();
        let (grid, fast) = sparse(&g, &t, &pts, &w);
        let slow = brute_force(&g, &t, &pts, &w);
        prop_assert_eq!(&fast, &slow);
        // Exact mode allocates only blocks that received evidence.
        let blocks: std::collections::BTreeSet<BlockKey> = slow.keys().map(|(b, _)| *b).collect();
        prop_assert_eq!(grid.len(), blocks.len());
    }
}

#[test]
fn thread_count_does_not_change_a_single_bit() {
    let g = Geometry::new(0.1, 3).unwrap();
    let t = KernelTable::new(&SparseKernel::new(10.0, 0.3).unwrap(), KernelForm::Exact);
    let pts: Vec<[f32; 3]> = (0..20_000)
        .map(|i| {
            let f = i as f32;
            [(f * 0.618_034).fract() * 8.0, (f * 0.414_213).fract() * 8.0, (f * 0.732_05).fract() * 2.0]
        })
        .collect();
    let w: Vec<f32> = (0..pts.len()).map(|i| (i % 7) as f32 / 7.0).collect();
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| sparse(&g, &t, &pts, &w).1)
    };
    let one = run(1);
    let two = run(2);
    let many = run(5);
    assert!(one == two && two == many);
}
