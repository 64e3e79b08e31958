//! What a live node has done, for its `~stats` service: clouds received,
//! mapped, dropped (bad input) and skipped (by design, e.g. the sensor did not
//! move), and the distributions of insert time, marker update time and
//! latency (from a cloud's stamp to the publication of markers that include it).

use std::sync::Mutex;

use serde_json::{json, Value};

#[derive(Default)]
struct Counts {
    received: u64,
    mapped: u64,
    dropped: u64,
    skipped: u64,
    insert_ms: Vec<f64>,
    markers_ms: Vec<f64>,
    /// Per cloud, the time of the marker update that published it.
    markers_ms_by_cloud: Vec<f64>,
    latency_ms: Vec<f64>,
}

/// Counters and samples, shared by the callbacks and the marker thread.
#[derive(Default)]
pub struct Stats(Mutex<Counts>);

/// `{"p50", "p95", "max"}` of `samples` (nearest rank); zeros when there are none.
pub fn percentiles(samples: &[f64]) -> Value {
    let mut s = samples.to_vec();
    s.sort_by(f64::total_cmp);
    let rank =
        |q: f64| if s.is_empty() { 0.0 } else { s[((q * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1] };
    json!({"p50": rank(0.5), "p95": rank(0.95), "max": s.last().copied().unwrap_or(0.0)})
}

impl Stats {
    fn with(&self, f: impl FnOnce(&mut Counts)) {
        f(&mut self.0.lock().expect("stats lock"));
    }

    pub fn received(&self) {
        self.with(|c| c.received += 1);
    }

    pub fn mapped(&self, insert_ms: f64) {
        self.with(|c| {
            c.mapped += 1;
            c.insert_ms.push(insert_ms);
        });
    }

    pub fn dropped(&self) {
        self.with(|c| c.dropped += 1);
    }

    pub fn skipped(&self) {
        self.with(|c| c.skipped += 1);
    }

    /// One marker update and the latencies of the clouds it published.
    pub fn markers(&self, ms: f64, latencies: impl IntoIterator<Item = f64>) {
        self.with(|c| {
            c.markers_ms.push(ms);
            let before = c.latency_ms.len();
            c.latency_ms.extend(latencies);
            let clouds = c.latency_ms.len() - before;
            c.markers_ms_by_cloud.extend(std::iter::repeat_n(ms, clouds));
        });
    }

    pub fn to_json(&self) -> Value {
        let c = self.0.lock().expect("stats lock");
        let by_cloud = &c.markers_ms_by_cloud;
        json!({
            "received": c.received,
            "mapped": c.mapped,
            "dropped": c.dropped,
            "skipped": c.skipped,
            "insert_ms": percentiles(&c.insert_ms),
            "markers_ms": percentiles(&c.markers_ms),
            "latency_ms": percentiles(&c.latency_ms),
            "latency_samples": c.latency_ms.len(),
            // Whether marker cost grows with the map: the updates that published the first and the last 100 clouds.
            "markers_ms_first_100": percentiles(&by_cloud[..by_cloud.len().min(100)]),
            "markers_ms_last_100": percentiles(&by_cloud[by_cloud.len().saturating_sub(100)..]),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentiles(&v), json!({"p50": 50.0, "p95": 95.0, "max": 100.0}));
        assert_eq!(percentiles(&[3.0]), json!({"p50": 3.0, "p95": 3.0, "max": 3.0}));
        assert_eq!(percentiles(&[]), json!({"p50": 0.0, "p95": 0.0, "max": 0.0}));
    }

    #[test]
    fn counts_and_samples_reach_the_json() {
        let s = Stats::default();
        s.received();
        s.received();
        s.mapped(12.0);
        s.dropped();
        s.markers(4.0, [30.0, 50.0]);
        let j = s.to_json();
        assert_eq!((j["received"].as_u64(), j["mapped"].as_u64(), j["dropped"].as_u64()), (Some(2), Some(1), Some(1)));
        assert_eq!(j["insert_ms"]["max"], 12.0);
        assert_eq!(j["latency_ms"]["p95"], 50.0);
        // Both clouds were published by the one 4 ms update.
        assert_eq!(j["markers_ms_first_100"]["max"], 4.0);
    }
}
