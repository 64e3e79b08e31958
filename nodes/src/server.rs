//! The mapping state every live node shares: the map, its marker topics and
//! the services `~save_map`, `~reset` and `~stats`.
//!
//! Inserting a scan holds the map lock for the insert only and notes the
//! blocks it touched. A marker thread then reads the drawn cells of those
//! blocks (taking the lock for a few hundred blocks at a time, so an insert
//! waits for one such read at most), and builds and sends the
//! markers of the tiles that changed without it ([`crate::live`]), at most
//! every `publish_period` seconds (default 0: as soon as the last update is
//! out). A topic nobody subscribes to is not drawn; it is drawn whole when its
//! first subscriber connects, and a new subscriber is sent every tile.
//!
//! A map with an occupancy layer also goes out as `octomap_msgs/Octomap` on
//! `octomap_binary` and `octomap_full`, as octomap_server publishes it (the
//! whole tree, so at most every `octomap_period` seconds, default 1, and only
//! while someone subscribes).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{anyhow, Result};
use mlmap::config::RawConfig;
use mlmap_core::{BlockKey, CellKind, InsertReport, Map, Scan};
use mlmap_io::export::{export, ExportOptions, Format};
use rayon::prelude::*;

use crate::drawings::{block_cells, plan, Drawing, DrawnCell};
use crate::live::LiveDrawing;
use crate::msg::octomap_msgs::Octomap;
use crate::msg::std_srvs::{Trigger, TriggerRes};
use crate::msg::visualization_msgs::MarkerArray;
use crate::octomap_topic::{octomap_messages, BINARY_TOPIC, FULL_TOPIC};
use crate::stats::Stats;

/// The cells a topic draws, block by block.
type BlockCells = Vec<(BlockKey, Vec<DrawnCell>)>;

/// The map `resume` names, checked against the configuration: `true` is
/// `map_file` if it exists (a first start begins empty), a path must exist.
fn resumed(cfg: &RawConfig, map_file: &Path) -> Result<Option<Map>> {
    let path = match cfg.get("resume") {
        None | Some(serde_yaml_ng::Value::Bool(false)) => return Ok(None),
        Some(serde_yaml_ng::Value::Bool(true)) if !map_file.exists() => {
            rosrust::ros_info!("resume: {} does not exist yet; starting an empty map", map_file.display());
            return Ok(None);
        }
        Some(serde_yaml_ng::Value::Bool(true)) => map_file.to_path_buf(),
        Some(serde_yaml_ng::Value::String(_)) => cfg.path("resume").expect("a string"),
        Some(other) => return Err(anyhow!("parameter `resume` must be true, false or a map file, not {other:?}")),
    };
    let map = mlmap::setup::resume_map(cfg, &path)?;
    rosrust::ros_info!("resume: continuing {} ({} scans)", path.display(), map.scans());
    Ok(Some(map))
}

/// Blocks read per hold of the map lock while drawing.
const READ_CHUNK: usize = 512;

/// What the inserts left for the marker thread.
#[derive(Default)]
struct Pending {
    blocks: BTreeSet<BlockKey>,
    /// Stamps of the clouds mapped since the last marker update.
    stamps: Vec<rosrust::Time>,
    reset: bool,
}

struct Shared {
    map: Mutex<Map>,
    /// The map changed since the OctoMap topics last looked.
    changed: std::sync::atomic::AtomicBool,
    pending: Mutex<Pending>,
    stats: Stats,
    files: (PathBuf, Option<PathBuf>),
    /// Layers whose first skipped scan was logged.
    told_skips: Mutex<BTreeSet<String>>,
}

/// A live map with its publishers; clone it into callbacks.
#[derive(Clone)]
pub struct MapServer {
    shared: Arc<Shared>,
    frame: String,
}

struct Topic {
    live: LiveDrawing,
    publisher: rosrust::Publisher<MarkerArray>,
    /// Subscribers at the last update, to notice new ones.
    seen: usize,
    /// The map changed while nobody listened: its cells are out of date.
    stale: bool,
}

/// The occupancy layer's OctoMap topics.
struct OctomapTopics {
    layer: String,
    binary: rosrust::Publisher<Octomap>,
    full: rosrust::Publisher<Octomap>,
    period: Duration,
    last: Option<Instant>,
    /// The map changed since the last messages.
    dirty: bool,
    seen: usize,
}

fn advertise<T: rosrust::Message>(topic: &str) -> Result<rosrust::Publisher<T>> {
    let mut p = rosrust::publish(topic, 8).map_err(|e| anyhow!("cannot advertise {topic}: {e}"))?;
    p.set_latching(true);
    Ok(p)
}

impl OctomapTopics {
    fn of(map: &Map, cfg: &RawConfig) -> Result<Option<Self>> {
        let Some((layer, _)) = map.layers().find(|(l, _)| l.cell_kind() == CellKind::Occupancy) else {
            return Ok(None);
        };
        Ok(Some(OctomapTopics {
            layer: layer.name().to_string(),
            binary: advertise(BINARY_TOPIC)?,
            full: advertise(FULL_TOPIC)?,
            period: Duration::from_secs_f64(cfg.f64_or("octomap_period", 1.0).max(0.0)),
            last: None,
            dirty: true,
            seen: 0,
        }))
    }

    /// Sends both messages when the map changed (or someone new listens) and the period has passed.
    fn publish_if_due(&mut self, map: &Mutex<Map>, frame: &str) {
        let n = self.binary.subscriber_count() + self.full.subscriber_count();
        let newcomer = n > self.seen;
        self.seen = n;
        if n == 0 || !(self.dirty || newcomer) || self.last.is_some_and(|t| t.elapsed() < self.period) && !newcomer {
            return;
        }
        let encoded = octomap_messages(&map.lock().expect("map lock"), &self.layer, frame, rosrust::now());
        (self.dirty, self.last) = (false, Some(Instant::now()));
        match encoded {
            Ok((binary, full)) => {
                for (p, m, topic) in [(&self.binary, binary, BINARY_TOPIC), (&self.full, full, FULL_TOPIC)] {
                    if let Err(e) = p.send(m) {
                        rosrust::ros_err!("cannot publish {topic}: {e}");
                    }
                }
            }
            Err(e) => {
                rosrust::ros_err!("{e:#}");
            }
        }
    }
}

impl MapServer {
    /// Starts serving `map`: advertises its marker topics, offers `~save_map`,
    /// `~reset` and `~stats`, and starts the marker thread.
    pub fn start(map: Map, cfg: &RawConfig, default_frame: &str) -> Result<(MapServer, Vec<rosrust::Service>)> {
        let map_file = cfg.path("map_file").unwrap_or_else(|| PathBuf::from("mlmap_map.mlmap"));
        let mut map = match resumed(cfg, &map_file)? {
            Some(saved) => saved,
            None => map,
        };
        // Bounded memory (`memory_radius`): the spill file beside the map file.
        let dir = map_file.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        mlmap::setup::bound_memory(cfg, &mut map, dir)?;
        let z_range = (cfg.f64_or("min_z", 0.0), cfg.f64_or("max_z", 0.0));
        let topics = plan(&map, cfg)
            .into_iter()
            .map(|p| {
                Ok(Topic {
                    publisher: advertise(&p.topic)?,
                    live: LiveDrawing::new(p.layer, p.drawing, z_range),
                    seen: 0,
                    stale: true,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let octomap = OctomapTopics::of(&map, cfg)?;
        let octomap_file = cfg.path("octomap_file").filter(|p| !p.as_os_str().is_empty());
        let server = MapServer {
            shared: Arc::new(Shared {
                map: Mutex::new(map),
                changed: Default::default(),
                pending: Mutex::new(Pending::default()),
                stats: Stats::default(),
                files: (map_file, octomap_file),
                told_skips: Mutex::default(),
            }),
            frame: cfg.str_or("frame_id", default_frame).trim_start_matches('/').to_string(),
        };
        let services = server.services()?;
        let period = Duration::from_secs_f64(cfg.f64_or("publish_period", 0.0).max(0.0));
        let drawer = server.clone();
        std::thread::spawn(move || drawer.draw_forever(topics, octomap, period));
        let autosave = cfg.f64_or("autosave_period", 0.0);
        if autosave > 0.0 {
            let saver = server.clone();
            std::thread::spawn(move || saver.autosave_forever(Duration::from_secs_f64(autosave)));
        }
        Ok((server, services))
    }

    /// Saves the map to `map_file` every `period` while it has changed, so a
    /// node that is killed and restarted with `resume` loses at most a period.
    fn autosave_forever(&self, period: Duration) {
        let mut saved_scans = self.with_map(|m| m.scans());
        while rosrust::is_ok() {
            std::thread::sleep(period);
            let map = self.shared.map.lock().expect("map lock");
            if map.scans() == saved_scans {
                continue;
            }
            let path = &self.shared.files.0;
            match mlmap::setup::save_map(&map, path) {
                Ok(()) => {
                    saved_scans = map.scans();
                    rosrust::ros_debug!("autosaved {} ({} scans)", path.display(), saved_scans);
                }
                Err(e) => {
                    rosrust::ros_err!("autosave: {e}");
                }
            }
        }
    }

    /// The map frame (markers are drawn in it).
    pub fn frame(&self) -> &str {
        &self.frame
    }

    /// The node's counters and timings (what `~stats` returns).
    pub fn stats(&self) -> &Stats {
        &self.shared.stats
    }

    /// Runs `f` on the locked map.
    pub fn with_map<R>(&self, f: impl FnOnce(&Map) -> R) -> R {
        f(&self.shared.map.lock().expect("map lock"))
    }

    /// Inserts a scan; a bad scan is logged with `what` and dropped, the map untouched.
    pub fn insert(&self, scan: &Scan, what: &str, stamp: rosrust::Time) -> bool {
        self.insert_with(what, stamp, |map| map.insert(scan).map_err(|e| e.to_string()))
    }

    /// Inserts with `f` (which may refuse with a reason, leaving the map
    /// unchanged); counts the cloud as mapped or dropped and hands the blocks
    /// it touched to the marker thread.
    pub fn insert_with(
        &self,
        what: &str,
        stamp: rosrust::Time,
        f: impl FnOnce(&mut Map) -> std::result::Result<InsertReport, String>,
    ) -> bool {
        let mut map = self.shared.map.lock().expect("map lock");
        let start = Instant::now();
        let done = f(&mut map);
        let ms = start.elapsed().as_secs_f64() * 1e3;
        drop(map);
        match done {
            Ok(report) => {
                self.shared.stats.mapped(ms);
                let mut told = self.shared.told_skips.lock().expect("skips lock");
                for l in report.layers.iter().filter(|l| l.skipped.is_some()) {
                    if told.insert(l.name.clone()) {
                        let why = l.skipped.as_deref().unwrap_or("");
                        rosrust::ros_info!("{what}: layer `{}` left out: {why} (said once per layer)", l.name);
                    }
                }
                drop(told);
                self.shared.changed.store(true, std::sync::atomic::Ordering::Relaxed);
                let mut pending = self.shared.pending.lock().expect("pending lock");
                pending.blocks.extend(report.touched);
                pending.stamps.push(stamp);
                true
            }
            Err(e) => self.dropped(what, &e),
        }
    }

    /// Counts a cloud as received.
    pub fn received(&self) {
        self.shared.stats.received();
    }

    /// Logs and counts a cloud that cannot be mapped; returns false.
    pub fn dropped(&self, what: &str, why: &dyn std::fmt::Display) -> bool {
        rosrust::ros_err!("{what} dropped: {why:#}; the map is unchanged");
        self.shared.stats.dropped();
        false
    }

    fn draw_forever(&self, mut topics: Vec<Topic>, mut octomap: Option<OctomapTopics>, period: Duration) {
        let mut last: Option<Instant> = None;
        while rosrust::is_ok() {
            std::thread::sleep(Duration::from_millis(5));
            if let Some(o) = &mut octomap {
                o.dirty |= self.shared.changed.swap(false, std::sync::atomic::Ordering::Relaxed);
                o.publish_if_due(&self.shared.map, &self.frame);
            }
            let counts: Vec<usize> = topics.iter().map(|t| t.publisher.subscriber_count()).collect();
            let newcomer = topics.iter().zip(&counts).any(|(t, &n)| n > t.seen || (n > 0 && t.stale));
            let due = last.is_none_or(|t| t.elapsed() >= period);
            let busy = {
                let p = self.shared.pending.lock().expect("pending lock");
                !p.stamps.is_empty() || p.reset
            };
            if newcomer || (busy && due) {
                self.draw(&mut topics, &counts);
                last = Some(Instant::now());
            }
        }
    }

    /// One marker update of every topic.
    fn draw(&self, topics: &mut [Topic], counts: &[usize]) {
        let start = Instant::now();
        let pending = std::mem::take(&mut *self.shared.pending.lock().expect("pending lock"));
        let blocks: Vec<BlockKey> = pending.blocks.into_iter().collect();
        let (resolution, stamp) = (self.with_map(|m| m.geometry().resolution()), rosrust::now());
        let arrays: Vec<Option<MarkerArray>> =
            topics.iter_mut().map(|t| pending.reset.then(|| t.live.clear(resolution, &self.frame, stamp))).collect();
        // Read under the lock (every wanted topic in one pass over the blocks), draw without it.
        let wanted: Vec<usize> = (0..topics.len()).filter(|&j| counts[j] > 0).collect();
        for (t, _) in topics.iter_mut().zip(counts).filter(|(_, &n)| n == 0) {
            t.stale |= !blocks.is_empty() || pending.reset;
        }
        let mut cells: Vec<Option<BlockCells>> = (0..topics.len()).map(|_| None).collect();
        let mut whole = vec![false; topics.len()];
        let (stale, fresh): (Vec<usize>, Vec<usize>) = wanted.iter().partition(|&&j| topics[j].stale);
        let mut passes: Vec<(Vec<usize>, Vec<BlockKey>)> = vec![(fresh, blocks.clone())];
        {
            let map = self.shared.map.lock().expect("map lock");
            passes.extend(stale.into_iter().map(|j| (vec![j], topics[j].live.all_blocks(&map))));
        }
        for (members, keys) in passes.into_iter().filter(|(m, _)| !m.is_empty()) {
            let mut per_block: Vec<Vec<Vec<DrawnCell>>> = Vec::with_capacity(keys.len());
            // The lock is taken per chunk of blocks, so an insert waits for one chunk at most.
            for chunk in keys.chunks(READ_CHUNK) {
                let map = self.shared.map.lock().expect("map lock");
                let drawings: Vec<(&dyn mlmap_core::Layer, &Drawing)> = members
                    .iter()
                    .map(|&j| {
                        (map.layer(&topics[j].live.layer).expect("topic of a map layer").0, &topics[j].live.drawing)
                    })
                    .collect();
                per_block.par_extend(chunk.par_iter().map(|&key| block_cells(&map, key, &drawings)));
            }
            // From per block and drawing to per drawing and block, moving the cells.
            let mut of_topic: Vec<Vec<(BlockKey, Vec<DrawnCell>)>> =
                members.iter().map(|_| Vec::with_capacity(keys.len())).collect();
            for (&key, drawn) in keys.iter().zip(per_block) {
                for (k, d) in drawn.into_iter().enumerate() {
                    of_topic[k].push((key, d));
                }
            }
            for (&j, c) in members.iter().zip(of_topic) {
                cells[j] = Some(c);
                whole[j] = topics[j].stale;
            }
        }
        let extract_ms = start.elapsed().as_secs_f64() * 1e3;
        // Building and sending stay on this thread: run on rayon's pool too, they slowed inserts.
        let frame = &self.frame;
        let drawn: Vec<(usize, bool)> = topics
            .iter_mut()
            .zip(cells)
            .zip(arrays)
            .enumerate()
            .map(|(j, ((t, cells), cleared))| {
                let mut out: Vec<MarkerArray> = cleared.into_iter().collect();
                let drew = cells.is_some();
                if let Some(cells) = cells {
                    let everything = whole[j] || counts[j] > t.seen;
                    out.push(t.live.update(cells, everything, resolution, frame, stamp));
                    t.stale = false;
                }
                let mut sent = 0;
                for array in out.into_iter().filter(|a| !a.markers.is_empty()) {
                    sent += array.markers.len();
                    if let Err(e) = t.publisher.send(array) {
                        rosrust::ros_err!("cannot publish markers of layer `{}`: {e}", t.live.layer);
                    }
                }
                (sent, drew)
            })
            .collect();
        let published = drawn.iter().any(|d| d.1);
        let sent: usize = drawn.iter().map(|d| d.0).sum();
        for (t, &n) in topics.iter_mut().zip(counts) {
            t.seen = n;
        }
        // An update that sent nothing (a newcomer to an empty map) is not a marker update.
        if published && (!pending.stamps.is_empty() || sent > 0) {
            let now = rosrust::now();
            let ms = start.elapsed().as_secs_f64() * 1e3;
            rosrust::ros_debug!(
                "markers: {} blocks of {} clouds read in {extract_ms:.1} ms, drawn and sent in {:.1} ms",
                blocks.len(),
                pending.stamps.len(),
                ms - extract_ms
            );
            let latency = |s: &rosrust::Time| (now.nanos() - s.nanos()) as f64 / 1e6;
            self.shared.stats.markers(ms, pending.stamps.iter().map(latency));
        }
    }

    /// Writes the native map and, if configured, an OctoMap file; returns what was written.
    pub fn save(&self, map_file: &Path, octomap_file: Option<&Path>) -> Result<String> {
        let map = self.shared.map.lock().expect("map lock");
        mlmap::setup::save_map(&map, map_file)?;
        let mut said = format!("wrote {} ({} scans)", map_file.display(), map.scans());
        if let Some(ot) = octomap_file {
            let format = match ot.extension().and_then(|e| e.to_str()) {
                Some("ot") => Format::Ot,
                _ => Format::Bt,
            };
            let report = export(&map, format, &ExportOptions::default(), ot)?;
            said += &format!(" and {} ({} leaves)", ot.display(), report.items);
        }
        Ok(said)
    }

    fn services(&self) -> Result<Vec<rosrust::Service>> {
        let saver = self.clone();
        let save = rosrust::service::<Trigger, _>("~save_map", move |_| {
            // Paths are read at call time, so `rosparam set ~map_file ...` before a call works.
            let param = |key: &str| rosrust::param(&format!("~{key}")).and_then(|p| p.get::<String>().ok());
            let files = &saver.shared.files;
            let map_file = param("map_file").map(PathBuf::from).unwrap_or_else(|| files.0.clone());
            let octomap = match param("octomap_file") {
                Some(p) if p.is_empty() => None,
                Some(p) => Some(PathBuf::from(p)),
                None => files.1.clone(),
            };
            Ok(match saver.save(&map_file, octomap.as_deref()) {
                Ok(message) => TriggerRes { success: true, message },
                Err(e) => {
                    rosrust::ros_err!("~save_map: {e:#}");
                    TriggerRes { success: false, message: format!("{e:#}") }
                }
            })
        })
        .map_err(|e| anyhow!("cannot offer ~save_map: {e}"))?;
        let resetter = self.clone();
        let reset = rosrust::service::<Trigger, _>("~reset", move |_| {
            resetter.shared.map.lock().expect("map lock").reset();
            resetter.shared.changed.store(true, std::sync::atomic::Ordering::Relaxed);
            let mut p = resetter.shared.pending.lock().expect("pending lock");
            (p.blocks, p.reset) = (BTreeSet::new(), true);
            Ok(TriggerRes { success: true, message: "map cleared".into() })
        })
        .map_err(|e| anyhow!("cannot offer ~reset: {e}"))?;
        let reporter = self.clone();
        let stats = rosrust::service::<Trigger, _>("~stats", move |_| {
            Ok(TriggerRes { success: true, message: reporter.shared.stats.to_json().to_string() })
        })
        .map_err(|e| anyhow!("cannot offer ~stats: {e}"))?;
        Ok(vec![save, reset, stats])
    }
}
