//! The point-query protocols of `mlmap eval points`: a confusion matrix
//! counted by hand, the online protocol against re-runs scan by scan, the
//! range filter and the second class mean.

mod common;

use common::{config, shared_data};
use mlmap::config::RawConfig;
use mlmap_cli::eval::{self, Confusion, PointOptions, Protocol};
use mlmap_core::{Map, Scan};

/// A wall at x = 2 m seen from the origin: class 1 for y < 0, class 2 for y > 0.
fn hand_made_map() -> Map {
    let mut cfg = RawConfig::default();
    let params = "resolution: 0.1\nblock_depth: 3\nnum_class: 4\nsf2: 10.0\nell: 0.2\nfree_resolution: 0.3\nvar_thresh: 1000.0\nlayers:\n  - { type: semantic, name: semantic }\n";
    cfg.load_str(params, "test").unwrap();
    let mut map = mlmap::setup::new_map(&cfg).unwrap();
    let points: Vec<[f32; 3]> =
        (0..1600).map(|i| [2.0, -1.0 + (i % 40) as f32 * 0.05, -1.0 + (i / 40) as f32 * 0.05]).collect();
    let labels = Some(points.iter().map(|p| if p[1] < 0.0 { 1 } else { 2 }).collect());
    map.insert(&Scan { points, labels, origin: [0.0; 3], ..Default::default() }).unwrap();
    map
}

#[test]
fn a_hand_made_map_gives_the_hand_counted_confusion() {
    let map = hand_made_map();
    // (point, ground truth, input label, how many): on the class-1 half, on the
    // class-2 half, far from the wall (unknown: predicts 0), ground truth 0.
    let (one, two, nowhere) = ([2.0, -0.5, 0.0], [2.0, 0.5, 0.0], [-3.0, 0.0, 0.0]);
    let groups: [([f32; 3], u32, u32, usize); 5] =
        [(one, 1, 1, 10), (two, 1, 2, 5), (two, 2, 3, 8), (nowhere, 3, 3, 4), (one, 0, 2, 3)];
    let mut points = Vec::new();
    let (mut gt, mut input) = (Vec::new(), Vec::new());
    for (p, g, l, n) in groups {
        points.extend(std::iter::repeat_n(p, n));
        gt.extend(std::iter::repeat_n(g, n));
        input.extend(std::iter::repeat_n(l, n));
    }
    let scan = Scan { points, labels: Some(input), origin: [0.0; 3], ..Default::default() };
    let opts = PointOptions { max_range: None, min_points: Some(5) };
    let e = eval::eval_points_with(&map, "semantic", 1, &opts, |_| Ok((scan.clone(), gt.clone()))).unwrap();

    let f = e.final_map.as_ref().unwrap();
    assert_eq!(f.confusion, vec![vec![0, 0, 0, 0], vec![0, 10, 5, 0], vec![0, 0, 8, 0], vec![4, 0, 0, 0]]);
    let iou = |c: u32| e.per_class.iter().find(|s| s.class == c).unwrap().final_iou.unwrap();
    assert!((iou(1) - 100.0 * 10.0 / 15.0).abs() < 1e-9); // tp 10, fn 5
    assert!((iou(2) - 100.0 * 8.0 / 13.0).abs() < 1e-9); // tp 8, fp 5
    assert_eq!(iou(3), 0.0); // 4 misses
    assert!((f.miou - (iou(1) + iou(2)) / 3.0).abs() < 1e-9);
    assert!((f.accuracy - 100.0 * 18.0 / 27.0).abs() < 1e-9);
    // Classes with at least 5 points: 1 (15) and 2 (8), not 3 (4).
    assert!((f.miou_min_points.unwrap() - (iou(1) + iou(2)) / 2.0).abs() < 1e-9);

    assert_eq!(e.input.confusion, vec![vec![0; 4], vec![0, 10, 5, 0], vec![0, 0, 0, 8], vec![0, 0, 0, 4]]);
    let input_iou = |c: u32| e.per_class.iter().find(|s| s.class == c).unwrap().input_iou;
    assert!((input_iou(1) - 100.0 * 10.0 / 15.0).abs() < 1e-9);
    assert_eq!(input_iou(2), 0.0);
    assert!((input_iou(3) - 100.0 * 4.0 / 12.0).abs() < 1e-9); // tp 4, fp 8
    assert_eq!(e.points, 27);
    assert_eq!(e.classes_present, 3);
}

#[test]
fn the_range_filter_keeps_the_points_near_their_own_scan() {
    let map = hand_made_map();
    // One point per metre along x, the scan's origin at x = 1.
    let points: Vec<[f32; 3]> = (0..10).map(|i| [i as f32, 0.0, 0.0]).collect();
    let scan = Scan { labels: Some(vec![1; 10]), points, origin: [1.0, 0.0, 0.0], ..Default::default() };
    let gt = vec![1; 10];
    let opts = PointOptions { max_range: Some(3.0), min_points: None };
    let e = eval::eval_points_with(&map, "semantic", 1, &opts, |_| Ok((scan.clone(), gt.clone()))).unwrap();
    assert_eq!(e.points, 5, "x = 0 ..= 4 are within 3 m of x = 1");
}

/// The online protocol equals, scan by scan, the final protocol of a map of
/// the scans so far scored on the last scan's points only.
fn online_equals_reruns(cfg: &RawConfig, scans: usize) {
    let source = mlmap::dataset::open(cfg).unwrap();
    let frame = |i: usize| Ok((source.scan(i)?, source.ground_truth(i)?.expect("ground truth")));
    let opts = PointOptions { max_range: Some(20.0), min_points: Some(100) };
    let mut map = mlmap::setup::new_map(cfg).unwrap();
    let both = eval::map_and_eval_points(&mut map, "semantic", scans, &opts, Protocol::Both, frame).unwrap();
    let online = both.online.as_ref().unwrap();

    let k = online.pooled.confusion.len();
    let mut pooled = Confusion::new(k);
    let mut mious = Vec::new();
    for i in 0..scans {
        let mut rerun = mlmap::setup::new_map(cfg).unwrap();
        for j in 0..=i {
            rerun.insert(&source.scan(j).unwrap()).unwrap();
        }
        let e = eval::eval_points_with(&rerun, "semantic", 1, &opts, |_| frame(i)).unwrap();
        let rows = &e.final_map.as_ref().unwrap().confusion;
        let mut c = Confusion::new(k);
        for (g, row) in rows.iter().enumerate() {
            for (p, &n) in row.iter().enumerate() {
                (0..n).for_each(|_| c.add(g as u32, p as u32));
            }
        }
        mious.push(c.miou());
        pooled = pooled.merge(&c);
    }
    assert_eq!(online.pooled.confusion, pooled.rows(), "pooled online confusion");
    assert_eq!(online.scans, scans);
    assert!((online.mean_scan_miou - mious.iter().sum::<f64>() / scans as f64).abs() < 1e-9);
    assert!(online.pooled.confusion.iter().flatten().sum::<u64>() > 0, "points were scored");

    // The final part of the same pass is the final protocol on the whole map.
    let alone = eval::eval_points(&map, "semantic", source.as_ref(), &opts).unwrap();
    assert_eq!(both.final_map.as_ref().unwrap().confusion, alone.final_map.as_ref().unwrap().confusion);
    assert_eq!(both.input.confusion, alone.input.confusion);
    eprintln!(
        "{scans} scans: final mIoU {:.2}, online {:.2} (mean of scans {:.2})",
        alone.final_map.unwrap().miou,
        online.pooled.miou,
        online.mean_scan_miou
    );
}

#[test]
fn online_scores_equal_reruns_scan_by_scan_on_the_synthetic_world() {
    online_equals_reruns(&config("semantic_bki.yaml", "synthetic.yaml", &["scan_num=3"]), 3);
}

#[test]
fn online_scores_equal_reruns_scan_by_scan_on_semantickitti() {
    if shared_data("semantickitti/sequences/08").is_none() {
        return;
    }
    online_equals_reruns(&config("semantic_bki.yaml", "semantickitti.yaml", &["scan_num=3"]), 3);
}
