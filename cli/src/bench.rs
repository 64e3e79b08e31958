//! Timing per scan and peak memory of mapping a dataset.

use std::time::Instant;

use anyhow::Result;
use mlmap_core::{prepare, Map};
use mlmap_datasets::ScanSource;
use serde::Serialize;

/// Summary of per-scan times in milliseconds (all 0 for no scans).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Timing {
    pub mean: f64,
    pub median: f64,
    pub min: f64,
    pub max: f64,
    /// Per-scan times only: the median of each tenth of the run, in order
    /// (fewer than 10 for runs of fewer than 10 scans).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub deciles: Vec<f64>,
}

#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    pub scans: usize,
    pub threads: usize,
    pub layers: Vec<String>,
    /// Wall time of `Map::insert` per scan (preparation included, file reading excluded), ms.
    pub per_scan_ms: Timing,
    /// The same time split into preparation and each layer's update, in update order.
    pub stages_ms: Vec<Stage>,
    pub peak_rss_mb: f64,
    pub blocks: usize,
    /// Blocks of the map (all layers) after each tenth of the run.
    pub blocks_by_decile: Vec<usize>,
    pub cells: usize,
    pub bytes_per_cell: f64,
    /// Bounded memory (`memory_radius`): what left RAM.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub memory: Option<MemoryReport>,
}

/// What bounded memory holds at the end of a run.
#[derive(Clone, Debug, Serialize)]
pub struct MemoryReport {
    pub radius_m: f64,
    pub evicted: mlmap_core::Evicted,
    /// Blocks (all layers) in the spill file at the end, and dropped over the run.
    pub spilled_blocks: usize,
    pub dropped_blocks: usize,
    pub spill_file_bytes: u64,
    /// Blocks moved out of RAM and back into it over the run.
    pub evictions: usize,
    pub restorations: usize,
}

impl MemoryReport {
    pub fn of(map: &Map) -> Option<MemoryReport> {
        map.spill().map(|s| MemoryReport {
            radius_m: s.radius(),
            evicted: s.evicted(),
            spilled_blocks: s.counts().0,
            dropped_blocks: s.counts().1,
            spill_file_bytes: s.file_bytes(),
            evictions: s.moves().evicted,
            restorations: s.moves().restored,
        })
    }
}

/// Saving the benchmarked map to a file and loading it back.
#[derive(Clone, Debug, Serialize)]
pub struct FileTiming {
    pub bytes: u64,
    pub save_ms: f64,
    pub load_ms: f64,
    /// Seconds per GB (10⁹ bytes) of map file.
    pub save_s_per_gb: f64,
    pub load_s_per_gb: f64,
    /// Peak RSS after mapping, after the save (saving streams: no rise), and
    /// after the load (which holds a second copy of the map beside the first).
    pub peak_rss_mb_mapped: f64,
    pub peak_rss_mb_saved: f64,
    pub peak_rss_mb_loaded: f64,
}

/// Saves `map` into a temporary folder in `dir` and loads it back, timed. A
/// map in bounded memory is not loaded back: that would hold all of it in RAM.
pub fn time_map_file(map: &Map, dir: &std::path::Path) -> Result<FileTiming> {
    let tmp = tempfile::tempdir_in(dir)?;
    let path = tmp.path().join("bench.mlmap");
    let peak_rss_mb_mapped = peak_rss_mb();
    let t = Instant::now();
    mlmap::setup::save_map(map, &path)?;
    let save_ms = t.elapsed().as_secs_f64() * 1e3;
    let peak_rss_mb_saved = peak_rss_mb();
    let bytes = std::fs::metadata(&path)?.len();
    let (mut load_ms, mut peak_rss_mb_loaded) = (0.0, peak_rss_mb_saved);
    if map.spill().is_none() {
        let t = Instant::now();
        let loaded = mlmap::setup::load_map(&path)?;
        load_ms = t.elapsed().as_secs_f64() * 1e3;
        peak_rss_mb_loaded = peak_rss_mb();
        drop(loaded);
    }
    let per_gb = |ms: f64| ms * 1e-3 / (bytes.max(1) as f64 * 1e-9);
    Ok(FileTiming {
        bytes,
        save_ms,
        load_ms,
        save_s_per_gb: per_gb(save_ms),
        load_s_per_gb: per_gb(load_ms),
        peak_rss_mb_mapped,
        peak_rss_mb_saved,
        peak_rss_mb_loaded,
    })
}

#[derive(Clone, Debug, Serialize)]
pub struct Stage {
    pub name: String,
    pub ms: Timing,
}

/// Peak resident set size of this process (VmHWM), in MB.
pub fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("VmHWM:")).map(str::to_string))
        .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse::<f64>().ok()))
        .map_or(0.0, |kb| kb / 1024.0)
}

pub fn timing(ms: &[f64]) -> Timing {
    if ms.is_empty() {
        return Timing::default();
    }
    let mut v = ms.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 };
    Timing { mean: v.iter().sum::<f64>() / n as f64, median, min: v[0], max: v[n - 1], deciles: Vec::new() }
}

/// The scan ranges of the tenths of a run of `n` scans (empty ones left out).
fn tenths(n: usize) -> impl Iterator<Item = std::ops::Range<usize>> {
    (0..10).map(move |d| d * n / 10..(d + 1) * n / 10).filter(|r| !r.is_empty())
}

/// [`timing`] with the median of each tenth of `ms`.
pub fn timing_with_deciles(ms: &[f64]) -> Timing {
    Timing { deciles: tenths(ms.len()).map(|r| timing(&ms[r]).median).collect(), ..timing(ms) }
}

/// Blocks of all layers together (a block any layer holds counts once).
fn union_blocks(map: &Map) -> usize {
    let mut keys: Vec<_> = map.layers().flat_map(|(_, g)| g.iter().map(|(k, _)| k)).collect();
    keys.sort_unstable();
    keys.dedup();
    keys.len()
}

/// Maps every scan, reading each just before its insertion (one scan in memory at a time).
pub fn bench(map: &mut Map, source: &dyn ScanSource, on_scan: impl Fn(usize)) -> Result<BenchResult> {
    let mut ms = Vec::with_capacity(source.len());
    // Stages by name, in order of first appearance: preparation, each layer's
    // evidence, each fold (one pass of the kernel, shared by the layers it names).
    let mut stages: Vec<(String, Vec<f64>)> = vec![("prepare".into(), Vec::new())];
    let mut record = |name: String, ms: f64| match stages.iter_mut().find(|(n, _)| *n == name) {
        Some((_, v)) => v.push(ms),
        None => stages.push((name, vec![ms])),
    };
    let ends: Vec<usize> = tenths(source.len()).map(|r| r.end).collect();
    let mut blocks_by_decile = Vec::with_capacity(ends.len());
    for i in 0..source.len() {
        let scan = source.scan(i)?;
        let t = Instant::now();
        // `Map::insert`'s two steps, timed apart.
        let prepared = prepare(&scan, map.scans(), &map.params().prepare, map.geometry())?;
        let prepare_ms = t.elapsed().as_secs_f64() * 1e3;
        let report = map.insert_prepared(&prepared)?;
        ms.push(t.elapsed().as_secs_f64() * 1e3);
        record("prepare".into(), prepare_ms);
        for layer in &report.layers {
            record(layer.name.clone(), layer.ms);
        }
        for fold in &report.folds {
            let what = if fold.free_space { "free space" } else { "fold" };
            record(format!("{what} {}", fold.layers.join("+")), fold.ms);
        }
        drop(scan);
        if ends.contains(&(i + 1)) {
            blocks_by_decile.push(union_blocks(map));
        }
        on_scan(i);
    }
    let s = map.summary();
    Ok(BenchResult {
        scans: source.len(),
        threads: rayon::current_num_threads(),
        layers: map.layer_names(),
        per_scan_ms: timing_with_deciles(&ms),
        stages_ms: stages.into_iter().map(|(name, v)| Stage { name, ms: timing(&v) }).collect(),
        peak_rss_mb: peak_rss_mb(),
        blocks: s.blocks,
        blocks_by_decile,
        cells: s.cells,
        bytes_per_cell: s.bytes_per_cell,
        memory: MemoryReport::of(map),
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn median_of_even_and_odd_counts() {
        assert_eq!(super::timing(&[3.0, 1.0, 2.0]).median, 2.0);
        assert_eq!(super::timing(&[4.0, 1.0, 2.0, 3.0]).median, 2.5);
        let t = super::timing(&[4.0, 1.0, 2.0, 3.0]);
        assert_eq!((t.mean, t.min, t.max), (2.5, 1.0, 4.0));
        assert_eq!(super::timing(&[]).max, 0.0);
    }

    #[test]
    fn deciles_are_the_medians_of_each_tenth() {
        let ms: Vec<f64> = (0..20).map(f64::from).collect();
        // Tenths of 20 scans: [0, 1], [2, 3], ...: medians 0.5, 2.5, ...
        let d = super::timing_with_deciles(&ms).deciles;
        assert_eq!(d, (0..10).map(|k| 2.0 * k as f64 + 0.5).collect::<Vec<_>>());
        assert_eq!(super::timing_with_deciles(&ms[..3]).deciles, vec![0.0, 1.0, 2.0], "3 scans: 3 tenths");
        assert!(super::timing(&ms).deciles.is_empty());
    }
}
