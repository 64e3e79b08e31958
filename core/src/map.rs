//! The multilayer map: geometry, kernel, preparation parameters, and the
//! layers with their grids, updated in dependency order.

use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::compat::Compat;
use crate::error::{MapError, Result};
use crate::geometry::{BlockKey, CellIndex, Geometry};
use crate::grid::LayerGrid;
use crate::integrate::{FoldRequest, FoldTarget, Folds, FreeField, FreeSpaceTerm, PlanCache};
use crate::kernel::{KernelForm, KernelTable, SparseKernel};
use crate::layer::{categorical_argmax, CellState, CellValue, Layer, LayerView, Posterior, UpdateContext};
use crate::prepare::{prepare, PrepareParams, PreparedScan};
use crate::scan::Scan;
use crate::spill::Spill;

/// Map-wide parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapParams {
    pub geometry: Geometry,
    pub kernel: SparseKernel,
    pub prepare: PrepareParams,
    /// Seed of every sampled pseudo-measurement.
    pub seed: u64,
}

impl MapParams {
    pub fn compat(&self) -> Compat {
        self.prepare.compat
    }

    /// Valid values a user may mean but rarely does, each as a sentence:
    /// a kernel shorter than half a cell (most cells get no evidence), cells
    /// over 10 m, or a kernel reaching more than 20 cells (every point then
    /// touches tens of thousands of cells).
    pub fn warnings(&self) -> Vec<String> {
        let (resolution, ell) = (self.geometry.resolution(), self.kernel.ell);
        let mut out = Vec::new();
        if ell < resolution / 2.0 {
            out.push(format!(
                "ell {ell} m is under half the resolution {resolution} m: points reach almost no cell but their own"
            ));
        }
        if resolution > 10.0 {
            out.push(format!("resolution {resolution} m: cells larger than 10 m"));
        }
        if ell > 20.0 * resolution {
            out.push(format!(
                "ell {ell} m reaches {:.0} cells of {resolution} m: every point updates ~{:.0e} cells; mapping will be slow",
                ell / resolution,
                (2.0 * ell / resolution).powi(3)
            ));
        }
        out
    }

    /// Checks every value as the constructors do (a map file's header is
    /// parsed without them).
    pub fn validate(&self) -> Result<()> {
        Geometry::new(self.geometry.resolution(), self.geometry.block_depth())?;
        SparseKernel::new(self.kernel.sf2, self.kernel.ell)?;
        self.prepare.validate()
    }
}

/// The most statistics a layer's cell may have (a semantic layer's classes).
pub const MAX_CHANNELS: usize = 1 << 16;

/// What one scan insertion did.
#[derive(Clone, Debug, Default, Serialize)]
pub struct InsertReport {
    pub sequence: u64,
    pub hits: usize,
    pub free_samples: usize,
    pub dropped_non_finite: usize,
    pub layers: Vec<LayerReport>,
    /// The folds run, in order.
    pub folds: Vec<FoldReport>,
    /// Blocks any fold reached (where cells may have changed), in key order.
    pub touched: Vec<BlockKey>,
}

/// What one layer did with a scan.
#[derive(Clone, Debug, Default, Serialize)]
pub struct LayerReport {
    pub name: String,
    /// (block, point) pairs folded.
    pub pairs: usize,
    /// Wall time of the layer's update (its evidence; the folds are timed apart).
    pub ms: f64,
    /// Why the layer did not take the scan (see [`Layer::skips`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skipped: Option<String>,
}

/// One pass of the kernel over a set of points, for one or more layers.
#[derive(Clone, Debug, Default, Serialize)]
pub struct FoldReport {
    pub layers: Vec<String>,
    /// (block, point) pairs; for dense free space, (region, beam) pairs.
    pub pairs: usize,
    /// Whether this is the scan's dense free field rather than a fold of points.
    pub free_space: bool,
    /// Wall time, planning included.
    pub ms: f64,
}

/// Per-layer statistics of the map.
#[derive(Clone, Debug, Default, Serialize)]
pub struct LayerSummary {
    pub name: String,
    pub kind: String,
    pub blocks: usize,
    pub cells: usize,
    pub states: BTreeMap<String, usize>,
    /// Most probable class → number of OCCUPIED cells (categorical layers).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub classes: BTreeMap<u32, usize>,
    pub memory_bytes: usize,
}

/// Map-wide statistics.
#[derive(Clone, Debug, Default, Serialize)]
pub struct MapSummary {
    pub scans: u64,
    /// Blocks allocated by any layer.
    pub blocks: usize,
    /// `blocks × cells per block`.
    pub cells: usize,
    pub layers: Vec<LayerSummary>,
    pub memory_bytes: usize,
    pub bytes_per_cell: f64,
}

/// A multilayer BKI map.
pub struct Map {
    params: MapParams,
    table: KernelTable,
    layers: Vec<Box<dyn Layer>>,
    grids: Vec<LayerGrid>,
    scans: u64,
    schedule: Schedule,
    /// Bounded memory: where blocks beyond the radius are (see `bounded`).
    spill: Option<Spill>,
}

/// When each layer (in update order) runs and is folded within a scan.
struct Schedule {
    /// The layers each one reads, by index.
    reads: Vec<Vec<usize>>,
    /// 0 for a layer that reads none, else one more than the highest level it reads.
    level: Vec<usize>,
    /// The level before which a layer's folds must have run: the lowest level
    /// that reads it, or `levels` for a layer nobody reads.
    due: Vec<usize>,
    levels: usize,
}

impl Schedule {
    /// For layers already in dependency order.
    fn new(layers: &[Box<dyn Layer>]) -> Schedule {
        let reads: Vec<Vec<usize>> = layers
            .iter()
            .map(|l| {
                let names = l.reads();
                (0..layers.len()).filter(|&j| names.iter().any(|r| r == layers[j].name())).collect()
            })
            .collect();
        let mut level: Vec<usize> = Vec::with_capacity(layers.len());
        for r in &reads {
            level.push(r.iter().map(|&j| level[j] + 1).max().unwrap_or(0));
        }
        let levels = level.iter().max().map_or(0, |m| m + 1);
        let due = (0..layers.len())
            .map(|i| (0..layers.len()).filter(|&j| reads[j].contains(&i)).map(|j| level[j]).min().unwrap_or(levels))
            .collect();
        Schedule { reads, level, due, levels }
    }
}

fn dependency_order(layers: &[Box<dyn Layer>]) -> Result<Vec<usize>> {
    let names: Vec<&str> = layers.iter().map(|l| l.name()).collect();
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            return Err(MapError::layer(n, "two layers have this name"));
        }
    }
    let deps: Vec<Vec<usize>> = layers
        .iter()
        .map(|l| {
            l.reads()
                .iter()
                .map(|r| {
                    names.iter().position(|n| n == r).ok_or_else(|| {
                        MapError::layer(l.name(), format!("reads layer `{r}`, which the map does not have"))
                    })
                })
                .collect::<Result<Vec<_>>>()
        })
        .collect::<Result<_>>()?;
    // Kahn's algorithm; ties keep the configured order.
    let mut order = Vec::with_capacity(layers.len());
    let mut placed = vec![false; layers.len()];
    while order.len() < layers.len() {
        let next = (0..layers.len()).find(|&i| !placed[i] && deps[i].iter().all(|&d| placed[d]));
        match next {
            Some(i) => {
                placed[i] = true;
                order.push(i);
            }
            None => {
                let stuck = (0..layers.len()).find(|&i| !placed[i]).map_or("", |i| names[i]);
                return Err(MapError::layer(stuck, "layers read each other in a cycle"));
            }
        }
    }
    Ok(order)
}

/// The folds of one level's requests `(layer, request)`, in order: each a set
/// of requests of distinct layers for the same points. A layer's requests
/// stay in the order it made them.
fn fold_groups(requests: &[(usize, FoldRequest)]) -> Vec<Vec<usize>> {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut last_group: BTreeMap<usize, usize> = BTreeMap::new();
    for (k, (layer, request)) in requests.iter().enumerate() {
        let after = last_group.get(layer).map_or(0, |g| g + 1);
        let g = (after..groups.len()).find(|&g| requests[groups[g][0]].1.same_points(request)).unwrap_or_else(|| {
            groups.push(Vec::new());
            groups.len() - 1
        });
        groups[g].push(k);
        last_group.insert(*layer, g);
    }
    groups
}

impl Map {
    /// A new, empty map. Layers are reordered so every layer runs after those it reads.
    pub fn new(params: MapParams, layers: Vec<Box<dyn Layer>>) -> Result<Self> {
        params.validate()?;
        if let Some(l) = layers.iter().find(|l| !(1..=MAX_CHANNELS).contains(&l.channels())) {
            return Err(MapError::layer(
                l.name(),
                format!("{} statistics per cell; a layer may have 1 to {MAX_CHANNELS}", l.channels()),
            ));
        }
        let cells = params.geometry.cells_per_block();
        let grids = layers.iter().map(|l| LayerGrid::new(l.channels(), cells)).collect();
        Self::from_parts(params, layers, grids, 0)
    }

    /// A map from saved parts (see [`crate::file`]).
    pub fn from_parts(
        params: MapParams,
        layers: Vec<Box<dyn Layer>>,
        grids: Vec<LayerGrid>,
        scans: u64,
    ) -> Result<Self> {
        params.validate()?;
        if !crate::integrate::check_support(&params.geometry, params.kernel.ell) {
            return Err(MapError::param(
                "ell",
                format!(
                    "{} m spans too many blocks of {} m; raise block_depth or lower ell",
                    params.kernel.ell,
                    params.geometry.block_size()
                ),
            ));
        }
        if layers.is_empty() {
            return Err(MapError::param("layers", "a map needs at least one layer"));
        }
        let order = dependency_order(&layers)?;
        let mut slots: Vec<Option<(Box<dyn Layer>, LayerGrid)>> = layers.into_iter().zip(grids).map(Some).collect();
        let (layers, grids): (Vec<_>, Vec<_>) =
            order.iter().map(|&i| slots[i].take().expect("each layer placed once")).unzip();
        for (l, g) in layers.iter().zip(&grids) {
            if g.channels() != l.channels() || g.cells_per_block() != params.geometry.cells_per_block() {
                return Err(MapError::layer(l.name(), "stored statistics do not match the layer's shape"));
            }
        }
        let form = match params.compat() {
            Compat::Exact => KernelForm::Exact,
            Compat::La3dm => KernelForm::La3dm,
        };
        let table = KernelTable::new(&params.kernel, form);
        let schedule = Schedule::new(&layers);
        Ok(Map { params, table, layers, grids, scans, schedule, spill: None })
    }

    pub fn params(&self) -> &MapParams {
        &self.params
    }

    pub fn geometry(&self) -> &Geometry {
        &self.params.geometry
    }

    /// The kernel of this map's parameters and inference mode.
    pub fn kernel_table(&self) -> &KernelTable {
        &self.table
    }

    pub fn scans(&self) -> u64 {
        self.scans
    }

    /// Layers in update order.
    pub fn layers(&self) -> impl Iterator<Item = (&dyn Layer, &LayerGrid)> {
        self.layers.iter().map(|l| &**l).zip(&self.grids)
    }

    pub fn layer(&self, name: &str) -> Option<(&dyn Layer, &LayerGrid)> {
        self.layers().find(|(l, _)| l.name() == name)
    }

    pub fn layer_names(&self) -> Vec<String> {
        self.layers.iter().map(|l| l.name().to_string()).collect()
    }

    /// Prepares a scan and folds it into every layer. On error the map is unchanged.
    pub fn insert(&mut self, scan: &Scan) -> Result<InsertReport> {
        let prepared = prepare(scan, self.scans, &self.params.prepare, &self.params.geometry)?;
        self.insert_prepared(&prepared)
    }

    /// Folds an already prepared scan into the layers that can use it (see
    /// [`Layer::skips`]); a scan no layer can use is an error. On error the map is unchanged.
    pub fn insert_prepared(&mut self, prepared: &PreparedScan) -> Result<InsertReport> {
        let compat = self.params.compat();
        let skipped = self.skipped_layers(prepared);
        if skipped.iter().all(Option::is_some) {
            let why: Vec<String> = self
                .layers
                .iter()
                .zip(&skipped)
                .map(|(l, s)| format!("layer `{}`: {}", l.name(), s.as_deref().unwrap_or_default()))
                .collect();
            return Err(MapError::BadScan {
                scan: prepared.sequence,
                reason: format!("no layer can use it ({})", why.join("; ")),
            });
        }
        for (l, s) in self.layers.iter().zip(&skipped) {
            if s.is_none() {
                l.check(prepared, compat)?;
            }
        }
        // After the checks, so a refused scan leaves RAM and spill as they were.
        if self.spill.is_some() {
            self.keep_near(prepared.origin.map(f64::from))?;
        }
        let mut report = InsertReport {
            sequence: prepared.sequence,
            hits: prepared.hits.len(),
            free_samples: prepared.free.len(),
            dropped_non_finite: prepared.dropped_non_finite,
            layers: self
                .layers
                .iter()
                .zip(&skipped)
                .map(|(l, s)| LayerReport { name: l.name().to_string(), skipped: s.clone(), ..Default::default() })
                .collect(),
            folds: Vec::new(),
            touched: Vec::new(),
        };
        let mut plans = PlanCache::default();
        let mut pending: Vec<(usize, FoldRequest)> = Vec::new();
        let mut pending_free: Vec<(usize, FreeSpaceTerm)> = Vec::new();
        let mut free_field: Option<FreeField> = None;
        for level in 0..self.schedule.levels {
            // Every layer of a level reads only lower levels, which are folded.
            for i in (0..self.layers.len()).filter(|&i| self.schedule.level[i] == level && skipped[i].is_none()) {
                let layer = &*self.layers[i];
                let inputs = self.schedule.reads[i]
                    .iter()
                    .map(|&j| LayerView {
                        layer: &*self.layers[j],
                        grid: &self.grids[j],
                        geometry: &self.params.geometry,
                    })
                    .collect();
                let ctx = UpdateContext {
                    scan: prepared,
                    geometry: &self.params.geometry,
                    compat,
                    prepare: &self.params.prepare,
                    seed: self.params.seed,
                    inputs,
                    fresh: self.schedule.reads[i].iter().map(|&j| skipped[j].is_none()).collect(),
                };
                let start = std::time::Instant::now();
                let mut folds = Folds::default();
                layer.update(&ctx, &mut folds)?;
                report.layers[i].ms = start.elapsed().as_secs_f64() * 1e3;
                let (requests, free) = folds.into_parts();
                pending.extend(requests.into_iter().map(|r| (i, r)));
                pending_free.extend(free.into_iter().map(|t| (i, t)));
            }
            // A layer's folds run before the first level that reads it, and as late
            // as that allows: layers that fold the same points then share a pass.
            let due: Vec<bool> = self.schedule.due.iter().map(|&d| d <= level + 1).collect();
            let (now, later): (Vec<_>, Vec<_>) = pending.into_iter().partition(|(i, _)| due[*i]);
            pending = later;
            self.run_folds(&now, &mut plans, &mut report);
            let (now, later): (Vec<_>, Vec<_>) = pending_free.into_iter().partition(|(i, _)| due[*i]);
            pending_free = later;
            self.add_free_space(prepared, &now, &mut free_field, &mut report);
        }
        report.touched.sort_unstable();
        report.touched.dedup();
        self.scans += 1;
        Ok(report)
    }

    /// Per layer, in update order, why it does not take this scan.
    fn skipped_layers(&self, prepared: &PreparedScan) -> Vec<Option<String>> {
        let mut skipped: Vec<Option<String>> = Vec::with_capacity(self.layers.len());
        for (i, layer) in self.layers.iter().enumerate() {
            // Layers are in dependency order, so what a layer reads is decided already.
            let fresh: Vec<bool> = self.schedule.reads[i].iter().map(|&j| skipped[j].is_none()).collect();
            skipped.push(layer.skips(prepared, &fresh));
        }
        skipped
    }

    /// Runs `requests` `(layer, request)`, in groups that share a pass.
    fn run_folds(&mut self, requests: &[(usize, FoldRequest)], plans: &mut PlanCache, report: &mut InsertReport) {
        for group in fold_groups(requests) {
            let start = std::time::Instant::now();
            let first = &requests[group[0]].1;
            let plan = plans.plan_for(
                &mut self.grids[requests[group[0]].0],
                &self.params.geometry,
                &self.table,
                first.support(),
                first.positions(),
            );
            // The group's layers are distinct, so their grids can be lent together.
            let mut grids: Vec<Option<&mut LayerGrid>> = self.grids.iter_mut().map(Some).collect();
            let mut targets: Vec<FoldTarget> = group
                .iter()
                .map(|&k| FoldTarget {
                    grid: grids[requests[k].0].take().expect("one request per layer in a group"),
                    request: &requests[k].1,
                })
                .collect();
            let done = plan.fold(&mut targets, &self.params.geometry, &self.table);
            report.touched.extend_from_slice(plan.keys());
            let mut fold = FoldReport { layers: Vec::new(), pairs: plan.pairs(), free_space: false, ms: 0.0 };
            for (&k, r) in group.iter().zip(done) {
                let layer = &mut report.layers[requests[k].0];
                layer.pairs += r.pairs;
                fold.layers.push(layer.name.clone());
            }
            fold.ms = start.elapsed().as_secs_f64() * 1e3;
            report.folds.push(fold);
        }
    }

    /// Adds the scan's dense free field to the layers of `terms`, computing
    /// it the first time one asks (once per scan, shared by all layers).
    fn add_free_space(
        &mut self,
        prepared: &PreparedScan,
        terms: &[(usize, FreeSpaceTerm)],
        field: &mut Option<FreeField>,
        report: &mut InsertReport,
    ) {
        if terms.is_empty() {
            return;
        }
        let start = std::time::Instant::now();
        let field = field.get_or_insert_with(|| {
            let returns: Vec<[f32; 3]> = prepared.in_range_hits().map(|i| prepared.hits.positions[i]).collect();
            FreeField::new(prepared.origin, &returns, &self.params.geometry, &self.params.kernel)
        });
        let mut fold = FoldReport { layers: Vec::new(), pairs: field.pairs, free_space: true, ms: 0.0 };
        for &(i, term) in terms {
            field.add_to(&mut self.grids[i], term.channel, term.value);
            fold.layers.push(report.layers[i].name.clone());
        }
        report.touched.extend(field.keys());
        fold.ms = start.elapsed().as_secs_f64() * 1e3;
        report.folds.push(fold);
    }

    /// Every layer's value at the cell containing `p`.
    pub fn value_at(&self, p: [f64; 3]) -> Result<Vec<(String, CellValue)>> {
        let cell = self.params.geometry.cell_of(p)?;
        Ok(self.value_of_cell(cell))
    }

    pub fn value_of_cell(&self, cell: CellIndex) -> Vec<(String, CellValue)> {
        let (block, local) = self.params.geometry.locate(cell);
        let key = block.key();
        self.layers()
            .enumerate()
            .map(|(i, (l, g))| {
                let stats = g.cell(key, local).or_else(|| self.spilled_cell(i, key, local));
                (l.name().to_string(), l.value(stats.as_deref()))
            })
            .collect()
    }

    /// One layer's value at `p` (`None` if the layer does not exist).
    pub fn layer_value_at(&self, layer: &str, p: [f64; 3]) -> Result<Option<CellValue>> {
        let cell = self.params.geometry.cell_of(p)?;
        let (block, local) = self.params.geometry.locate(cell);
        Ok(self.layer(layer).map(|(l, g)| l.value(g.cell(block.key(), local).as_deref())))
    }

    /// Known cells of a layer whose centres lie in the box `[min, max]`.
    pub fn cells_in_box(&self, layer: &str, min: [f64; 3], max: [f64; 3]) -> Result<Vec<(CellIndex, CellValue)>> {
        let (l, g) = self.layer(layer).ok_or_else(|| MapError::layer(layer, "no such layer"))?;
        let geo = &self.params.geometry;
        let lo = geo.cell_of(min)?;
        let hi = geo.cell_of(max)?;
        let mut out = Vec::new();
        for z in lo.0[2]..=hi.0[2] {
            for y in lo.0[1]..=hi.0[1] {
                for x in lo.0[0]..=hi.0[0] {
                    let c = CellIndex([x, y, z]);
                    let centre = geo.cell_center(c);
                    if (0..3).any(|a| centre[a] < min[a] || centre[a] > max[a]) {
                        continue;
                    }
                    let (b, i) = geo.locate(c);
                    let v = l.value(g.cell(b.key(), i).as_deref());
                    if v.state.is_known() {
                        out.push((c, v));
                    }
                }
            }
        }
        Ok(out)
    }

    /// Walks the cells a ray crosses (3-D DDA) up to `max_range` and returns
    /// the first one whose state in `layer` is OCCUPIED, with its distance.
    pub fn cast_ray(
        &self,
        layer: &str,
        origin: [f64; 3],
        direction: [f64; 3],
        max_range: f64,
    ) -> Result<Option<(f64, CellIndex, CellValue)>> {
        let (l, g) = self.layer(layer).ok_or_else(|| MapError::layer(layer, "no such layer"))?;
        let geo = &self.params.geometry;
        let norm = direction.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(MapError::param("direction", "must be a non-zero finite vector"));
        }
        let d = [direction[0] / norm, direction[1] / norm, direction[2] / norm];
        let res = geo.resolution();
        let mut cell = geo.cell_of(origin)?;
        let mut t_max = [0.0f64; 3];
        let mut t_delta = [0.0f64; 3];
        let mut step = [0i32; 3];
        for a in 0..3 {
            if d[a] > 0.0 {
                step[a] = 1;
                t_max[a] = ((cell.0[a] as f64 + 1.0) * res - origin[a]) / d[a];
                t_delta[a] = res / d[a];
            } else if d[a] < 0.0 {
                step[a] = -1;
                t_max[a] = (cell.0[a] as f64 * res - origin[a]) / d[a];
                t_delta[a] = -res / d[a];
            } else {
                t_max[a] = f64::INFINITY;
                t_delta[a] = f64::INFINITY;
            }
        }
        let mut t = 0.0;
        while t <= max_range {
            let (b, i) = geo.locate(cell);
            let v = l.value(g.cell(b.key(), i).as_deref());
            if v.state == CellState::Occupied {
                return Ok(Some((t, cell, v)));
            }
            let a = (0..3).min_by(|&x, &y| t_max[x].total_cmp(&t_max[y])).expect("three axes");
            t = t_max[a];
            t_max[a] += t_delta[a];
            cell.0[a] += step[a];
        }
        Ok(None)
    }

    /// Statistics of every layer.
    pub fn summary(&self) -> MapSummary {
        let n = self.params.geometry.cells_per_block();
        let mut all: Vec<BlockKey> = self.grids.iter().flat_map(|g| g.iter().map(|(k, _)| k)).collect();
        all.par_sort_unstable();
        all.dedup();
        let layers: Vec<LayerSummary> = self
            .layers()
            .map(|(l, g)| {
                // Counted per block without allocating: state via `Layer::state`,
                // the class of OCCUPIED categorical cells from the posterior.
                let (counts, classes) = g
                    .iter()
                    .collect::<Vec<_>>()
                    .par_iter()
                    .map(|(_, data)| {
                        let mut s = [0usize; 4];
                        let mut k = BTreeMap::<u32, usize>::new();
                        for cell in data.cells() {
                            let state = l.state(Some(&cell));
                            s[state as usize] += 1;
                            if state == CellState::Occupied {
                                if let Posterior::Categorical { evidence, prior } = l.posterior(&cell) {
                                    *k.entry(categorical_argmax(evidence, prior) as u32).or_default() += 1;
                                }
                            }
                        }
                        (s, k)
                    })
                    .reduce(
                        || ([0usize; 4], BTreeMap::new()),
                        |(mut s1, mut k1), (s2, k2)| {
                            for (a, b) in s1.iter_mut().zip(s2) {
                                *a += b;
                            }
                            for (a, b) in k2 {
                                *k1.entry(a).or_default() += b;
                            }
                            (s1, k1)
                        },
                    );
                let states = [CellState::Unknown, CellState::Free, CellState::Occupied, CellState::Observed]
                    .into_iter()
                    .filter(|st| counts[*st as usize] > 0)
                    .map(|st| (st.name().to_string(), counts[st as usize]))
                    .collect();
                LayerSummary {
                    name: l.name().to_string(),
                    kind: l.kind().to_string(),
                    blocks: g.len(),
                    cells: g.len() * n,
                    states,
                    classes,
                    memory_bytes: g.memory_bytes(),
                }
            })
            .collect();
        let memory: usize = layers.iter().map(|l| l.memory_bytes).sum();
        let cells = all.len() * n;
        MapSummary {
            scans: self.scans,
            blocks: all.len(),
            cells,
            memory_bytes: memory,
            bytes_per_cell: if cells > 0 { memory as f64 / cells as f64 } else { 0.0 },
            layers,
        }
    }

    /// Adds another map's evidence to this one (BKI posteriors add). Both maps
    /// must have the same parameters and layers.
    pub fn merge(&mut self, other: &Map) -> Result<()> {
        if self.params != other.params {
            return Err(MapError::param("map", "maps with different parameters cannot be merged"));
        }
        if self.layers.len() != other.layers.len() {
            return Err(MapError::param("layers", "maps with different layers cannot be merged"));
        }
        for (a, b) in self.layers.iter().zip(&other.layers) {
            if a.name() != b.name() || a.kind() != b.kind() || a.params() != b.params() {
                return Err(MapError::layer(a.name(), "differs between the two maps"));
            }
        }
        for (g, o) in self.grids.iter_mut().zip(&other.grids) {
            g.add(o);
        }
        self.scans += other.scans;
        Ok(())
    }

    /// The layers' grids, in update order, for moving blocks in and out of RAM (`bounded`).
    pub(crate) fn grids_mut(&mut self) -> &mut [LayerGrid] {
        &mut self.grids
    }

    pub(crate) fn set_spill(&mut self, spill: Spill) {
        self.spill = Some(spill);
    }

    pub(crate) fn take_spill(&mut self) -> Option<Spill> {
        self.spill.take()
    }

    /// Where blocks out of RAM are, in bounded memory.
    pub fn spill(&self) -> Option<&Spill> {
        self.spill.as_ref()
    }

    /// Parts for saving: parameters, layers, grids, scan count.
    pub fn parts(&self) -> (&MapParams, &[Box<dyn Layer>], &[LayerGrid], u64) {
        (&self.params, &self.layers, &self.grids, self.scans)
    }

    /// Removes every layer's evidence.
    pub fn reset(&mut self) {
        let n = self.params.geometry.cells_per_block();
        for (g, l) in self.grids.iter_mut().zip(&self.layers) {
            *g = LayerGrid::new(l.channels(), n);
        }
        if let Some(s) = self.spill.as_mut() {
            s.clear();
        }
        self.scans = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::Support;

    #[test]
    fn folds_share_a_pass_per_point_set_and_keep_each_layers_order() {
        let request = |p: f32| FoldRequest::new(Support::Exact, vec![[p, 0.0, 0.0]], |_| [(0, 1.0)]);
        let requests =
            vec![(0, request(1.0)), (1, request(1.0)), (0, request(2.0)), (1, request(2.0)), (2, request(1.0))];
        assert_eq!(fold_groups(&requests), vec![vec![0, 1, 4], vec![2, 3]]);
        // A layer's second fold of the same points waits for the next pass.
        let twice = vec![(0, request(1.0)), (0, request(1.0)), (1, request(1.0))];
        assert_eq!(fold_groups(&twice), vec![vec![0, 2], vec![1]]);
    }
}
