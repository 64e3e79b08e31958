//! The mapping state every live node shares: the map, its marker publishers
//! (rate-limited, latched), and the `~save_map` and `~reset` services.
//!
//! Markers are rebuilt from the map at most every `publish_period` seconds;
//! the last change is always published (a background thread flushes it), so
//! RViz ends up showing the final map even when updates come faster. Topics
//! nobody subscribes to are not built until someone does.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{anyhow, Result};
use mlmap::config::RawConfig;
use mlmap_core::{Map, Scan};
use mlmap_io::export::{export, ExportOptions, Format};

use crate::drawings::{draw, plan, Drawing};
use crate::markers::{marker_array, occupancy_cubes, Cubes};
use crate::msg::std_srvs::{Trigger, TriggerRes};
use crate::msg::visualization_msgs::MarkerArray;

struct Topic {
    layer: String,
    drawing: Drawing,
    publisher: rosrust::Publisher<MarkerArray>,
}

struct State {
    map: Map,
    dirty: bool,
    last_publish: Option<Instant>,
    variance_max: BTreeMap<String, f32>,
    /// Per topic: the map changed while nobody listened, so its markers were not built.
    stale: Vec<bool>,
}

/// A live map with its publishers; clone it into callbacks.
#[derive(Clone)]
pub struct MapServer {
    state: Arc<Mutex<State>>,
    topics: Arc<Vec<Topic>>,
    frame: String,
    period: Duration,
    min_z: f64,
    max_z: f64,
    files: Arc<(PathBuf, Option<PathBuf>)>,
}

fn advertise(topic: &str) -> Result<rosrust::Publisher<MarkerArray>> {
    let mut p = rosrust::publish(topic, 2).map_err(|e| anyhow!("cannot advertise {topic}: {e}"))?;
    p.set_latching(true);
    Ok(p)
}

/// The marker topics of a map's layers, advertised.
fn topics(map: &Map, cfg: &RawConfig) -> Result<Vec<Topic>> {
    plan(map, cfg)
        .into_iter()
        .map(|p| Ok(Topic { publisher: advertise(&p.topic)?, layer: p.layer, drawing: p.drawing }))
        .collect()
}

impl MapServer {
    /// Starts serving `map`: advertises the marker topics and the services `~save_map`, `~reset`.
    pub fn start(map: Map, cfg: &RawConfig, default_frame: &str) -> Result<(MapServer, Vec<rosrust::Service>)> {
        Self::start_with_services(map, cfg, default_frame, "~")
    }

    /// As [`MapServer::start`], with the services under `prefix` (e.g. `~traversability/`).
    pub fn start_with_services(
        map: Map,
        cfg: &RawConfig,
        default_frame: &str,
        prefix: &str,
    ) -> Result<(MapServer, Vec<rosrust::Service>)> {
        let topics = topics(&map, cfg)?;
        let map_file = cfg.path("map_file").unwrap_or_else(|| PathBuf::from("mlmap_map.mlmap"));
        let octomap_file = cfg.path("octomap_file").filter(|p| !p.as_os_str().is_empty());
        let server = MapServer {
            state: Arc::new(Mutex::new(State {
                map,
                dirty: true,
                last_publish: None,
                variance_max: BTreeMap::new(),
                stale: vec![true; topics.len()],
            })),
            topics: Arc::new(topics),
            frame: cfg.str_or("frame_id", default_frame).trim_start_matches('/').to_string(),
            period: Duration::from_secs_f64(cfg.f64_or("publish_period", 1.0).max(0.0)),
            min_z: cfg.f64_or("min_z", 0.0),
            max_z: cfg.f64_or("max_z", 0.0),
            files: Arc::new((map_file, octomap_file)),
        };
        let services = server.services(prefix)?;
        let flusher = server.clone();
        std::thread::spawn(move || {
            while rosrust::is_ok() {
                flusher.publish_if_due();
                std::thread::sleep(Duration::from_millis(20));
            }
        });
        Ok((server, services))
    }

    /// The map frame (markers are drawn in it).
    pub fn frame(&self) -> &str {
        &self.frame
    }

    /// Runs `f` on the map; marks it changed when `f` returns true.
    pub fn update<R>(&self, f: impl FnOnce(&mut Map) -> (R, bool)) -> R {
        let mut s = self.state.lock().expect("map lock");
        let (r, changed) = f(&mut s.map);
        s.dirty |= changed;
        drop(s);
        if changed {
            self.publish_if_due();
        }
        r
    }

    /// Inserts a scan; a bad scan is logged with `what` and dropped, the map untouched.
    pub fn insert(&self, scan: &Scan, what: &str) -> bool {
        self.update(|map| match map.insert(scan) {
            Ok(_) => (true, true),
            Err(e) => {
                rosrust::ros_err!("{what} dropped: {e}; the map is unchanged");
                (false, false)
            }
        })
    }

    /// Rebuilds and sends the markers of the topics someone listens to, when the
    /// map changed and the period has passed, or when a topic that was skipped
    /// gets its first subscriber (building markers of large maps is costly, and
    /// most of the variance maps usually have no one watching).
    fn publish_if_due(&self) {
        let wanted: Vec<bool> = self.topics.iter().map(|t| t.publisher.subscriber_count() > 0).collect();
        let mut s = self.state.lock().expect("map lock");
        let refresh = s.dirty && s.last_publish.is_none_or(|t| t.elapsed() >= self.period);
        let build: Vec<usize> = (0..self.topics.len()).filter(|&j| wanted[j] && (refresh || s.stale[j])).collect();
        if refresh {
            for (j, w) in wanted.iter().enumerate() {
                s.stale[j] = !w;
            }
            s.dirty = false;
            s.last_publish = Some(Instant::now());
        }
        if build.is_empty() {
            return;
        }
        let stamp = rosrust::now();
        let res = s.map.geometry().resolution();
        let mut arrays = Vec::with_capacity(build.len());
        // An occupancy layer's occupied and free cubes come from one pass over its cells.
        let mut occupancy: BTreeMap<&str, (Cubes, Cubes)> = BTreeMap::new();
        let state = &mut *s;
        for &j in &build {
            let t = &self.topics[j];
            let (layer, _) = state.map.layer(&t.layer).expect("topic of a map layer");
            let cubes: Cubes = match &t.drawing {
                Drawing::Occupied | Drawing::Free => {
                    let pair = occupancy
                        .entry(t.layer.as_str())
                        .or_insert_with(|| occupancy_cubes(&state.map, layer, self.min_z, self.max_z));
                    std::mem::take(if matches!(t.drawing, Drawing::Occupied) { &mut pair.0 } else { &mut pair.1 })
                }
                other => {
                    let max = state.variance_max.entry(t.layer.clone()).or_insert(0.0);
                    draw(other, &state.map, layer, max, (self.min_z, self.max_z))
                }
            };
            arrays.push(marker_array(&cubes, res, &self.frame, stamp));
            state.stale[j] = false;
        }
        drop(s);
        for (&j, a) in build.iter().zip(arrays) {
            let t = &self.topics[j];
            if let Err(e) = t.publisher.send(a) {
                rosrust::ros_err!("cannot publish markers of layer `{}`: {e}", t.layer);
            }
        }
    }

    /// Writes the native map and, if configured, an OctoMap file; returns what was written.
    pub fn save(&self, map_file: &Path, octomap_file: Option<&Path>) -> Result<String> {
        let s = self.state.lock().expect("map lock");
        mlmap::setup::save_map(&s.map, map_file)?;
        let mut said = format!("wrote {} ({} scans)", map_file.display(), s.map.scans());
        if let Some(ot) = octomap_file {
            let format = match ot.extension().and_then(|e| e.to_str()) {
                Some("ot") => Format::Ot,
                _ => Format::Bt,
            };
            let report = export(&s.map, format, &ExportOptions::default(), ot)?;
            said += &format!(" and {} ({} leaves)", ot.display(), report.items);
        }
        Ok(said)
    }

    fn services(&self, prefix: &str) -> Result<Vec<rosrust::Service>> {
        let saver = self.clone();
        let prefix = prefix.to_string();
        let services_prefix = prefix.clone();
        let save = rosrust::service::<Trigger, _>(&format!("{prefix}save_map"), move |_| {
            // Paths are read at call time, so `rosparam set ~map_file ...` before a call works.
            let param = |key: &str| rosrust::param(&format!("{prefix}{key}")).and_then(|p| p.get::<String>().ok());
            let map_file = param("map_file").map(PathBuf::from).unwrap_or_else(|| saver.files.0.clone());
            let octomap = match param("octomap_file") {
                Some(p) if p.is_empty() => None,
                Some(p) => Some(PathBuf::from(p)),
                None => saver.files.1.clone(),
            };
            Ok(match saver.save(&map_file, octomap.as_deref()) {
                Ok(message) => TriggerRes { success: true, message },
                Err(e) => {
                    rosrust::ros_err!("~save_map: {e:#}");
                    TriggerRes { success: false, message: format!("{e:#}") }
                }
            })
        })
        .map_err(|e| anyhow!("cannot offer {services_prefix}save_map: {e}"))?;
        let resetter = self.clone();
        let reset = rosrust::service::<Trigger, _>(&format!("{services_prefix}reset"), move |_| {
            resetter.update(|map| {
                map.reset();
                ((), true)
            });
            Ok(TriggerRes { success: true, message: "map cleared".into() })
        })
        .map_err(|e| anyhow!("cannot offer {services_prefix}reset: {e}"))?;
        Ok(vec![save, reset])
    }
}
