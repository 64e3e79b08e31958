//! Layers that fold the same points share one pass (`Plan::fold` with several
//! targets); each grid must come out exactly as if folded on its own.

use mlmap_core::{
    integrate, BlockCoord, BlockKey, FoldRequest, FoldTarget, Geometry, KernelForm, KernelTable, LayerGrid, Plan,
    PlanCache, SparseKernel, Support,
};

fn points(n: usize) -> Vec<[f32; 3]> {
    (0..n)
        .map(|i| {
            let f = i as f32;
            [(f * 0.618_034).fract() * 4.0, (f * 0.414_213).fract() * 4.0, (f * 0.732_05).fract() * 1.5]
        })
        .collect()
}

fn bits(grid: &LayerGrid) -> Vec<(u64, Vec<u32>)> {
    grid.sorted_keys()
        .into_iter()
        .map(|k| (k.0, grid.block(k).unwrap().cells().flatten().map(f32::to_bits).collect()))
        .collect()
}

#[test]
fn a_shared_pass_equals_separate_folds() {
    for (res, depth, form, support) in
        [(0.1, 3, KernelForm::Exact, Support::Exact), (0.2, 2, KernelForm::La3dm, Support::La3dm)]
    {
        let g = Geometry::new(res, depth).unwrap();
        let t = KernelTable::new(&SparseKernel::new(10.0, 0.3).unwrap(), form);
        let pts = points(3000);
        let class = |i: usize| [((i * 7) % 5, 1.0)];
        let beta = |i: usize| [(0, (i % 3) as f32 / 2.0), (1, 1.0 - (i % 3) as f32 / 2.0)];

        let (mut alone_a, mut alone_b) =
            (LayerGrid::new(5, g.cells_per_block()), LayerGrid::new(2, g.cells_per_block()));
        integrate(&mut alone_a, &g, &t, support, &pts, class);
        integrate(&mut alone_b, &g, &t, support, &pts, beta);

        let (mut a, mut b) = (LayerGrid::new(5, g.cells_per_block()), LayerGrid::new(2, g.cells_per_block()));
        let (ra, rb) = (FoldRequest::new(support, pts.clone(), class), FoldRequest::new(support, pts.clone(), beta));
        assert!(ra.same_points(&rb));
        let plan = Plan::new(&mut a, &g, &t, support, &pts);
        let reports = plan.fold(
            &mut [FoldTarget { grid: &mut a, request: &ra }, FoldTarget { grid: &mut b, request: &rb }],
            &g,
            &t,
        );
        assert_eq!(reports.len(), 2);
        assert_eq!(reports[0].pairs, reports[1].pairs);
        assert!(!alone_a.is_empty());
        assert_eq!(bits(&a), bits(&alone_a), "{support:?}: the 5-channel grid");
        assert_eq!(bits(&b), bits(&alone_b), "{support:?}: the 2-channel grid");
        // Planes exist only for channels the points named.
        assert!(a.planes() < a.len() * 5);
    }
}

#[test]
fn a_plan_narrowed_to_fewer_points_folds_as_a_new_one() {
    for (form, support) in [(KernelForm::Exact, Support::Exact), (KernelForm::La3dm, Support::La3dm)] {
        let g = Geometry::new(0.1, 3).unwrap();
        let t = KernelTable::new(&SparseKernel::new(10.0, 0.3).unwrap(), form);
        let all = points(3000);
        // Every third point left out, as a layer without free samples or with failed reads would.
        let some: Vec<[f32; 3]> = all.iter().enumerate().filter(|(i, _)| i % 3 != 1).map(|(_, p)| *p).collect();
        let beta = |i: usize| [(0, (i % 4) as f32 / 3.0), (1, 1.0 - (i % 4) as f32 / 3.0)];

        let mut alone = LayerGrid::new(2, g.cells_per_block());
        let fresh = integrate(&mut alone, &g, &t, support, &some, beta);

        let mut first = LayerGrid::new(1, g.cells_per_block());
        let full = Plan::new(&mut first, &g, &t, support, &all);
        assert!(full.restricted(support, &some).is_some(), "{support:?}");
        let reversed: Vec<[f32; 3]> = some.iter().rev().copied().collect();
        assert!(full.restricted(support, &reversed).is_none(), "{support:?}: not in the plan's order");
        let mut foreign = some.clone();
        foreign[7][0] += 0.01;
        assert!(full.restricted(support, &foreign).is_none(), "{support:?}: a point the plan lacks");

        let mut plans = PlanCache::default();
        plans.plan_for(&mut first, &g, &t, support, &all);
        let mut grid = LayerGrid::new(2, g.cells_per_block());
        let plan = plans.plan_for(&mut grid, &g, &t, support, &some);
        assert_eq!(plan.pairs(), fresh.pairs, "{support:?}");
        let request = FoldRequest::new(support, some.clone(), beta);
        plan.fold(&mut [FoldTarget { grid: &mut grid, request: &request }], &g, &t);
        assert_eq!(grid.len(), alone.len(), "{support:?}: blocks");
        assert_eq!(bits(&grid), bits(&alone), "{support:?}");
    }
}

#[test]
fn a_scan_into_a_map_far_larger_than_itself_folds_the_same() {
    // 40k blocks elsewhere make the plan group its pairs by a radix sort of
    // the pairs instead of a counting sort over every block of the grid.
    let g = Geometry::new(0.1, 3).unwrap();
    let t = KernelTable::new(&SparseKernel::new(10.0, 0.3).unwrap(), KernelForm::Exact);
    let pts = points(300);
    let beta = |i: usize| [(0, (i % 4) as f32 / 3.0), (1, 1.0 - (i % 4) as f32 / 3.0)];
    let mut small = LayerGrid::new(2, g.cells_per_block());
    let report = integrate(&mut small, &g, &t, Support::Exact, &pts, beta);
    assert!(40_000 > 4 * report.pairs, "the large map must take the other path");

    let mut large = LayerGrid::new(2, g.cells_per_block());
    for i in 0..40_000 {
        large.slot_or_insert(BlockCoord([100 + i % 200, 100 + i / 200, -50]).key());
    }
    integrate(&mut large, &g, &t, Support::Exact, &pts, beta);
    let touched: Vec<(u64, Vec<u32>)> =
        bits(&large).into_iter().filter(|(k, _)| small.contains(BlockKey(*k))).collect();
    assert_eq!(touched, bits(&small));
    assert_eq!(large.len(), 40_000 + small.len());
}
