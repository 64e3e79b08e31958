//! The layer registry: which layer kinds a map can have, how each is built
//! from its `layers:` entry and rebuilt from a map file. [`Registry::builtin`]
//! knows the four plugins; an application adds its own kind with
//! [`Registry::register`] and nothing else in mlmap changes, since exports,
//! evaluation and drawings go by [`mlmap_core::CellKind`].

use std::collections::BTreeMap;

use mlmap_core::{file::LayerHeader, Compat, Layer};
use mlmap_gaussian::{GaussianLayer, GaussianParams};
use mlmap_occupancy::{OccupancyLayer, OccupancyParams};
use mlmap_semantic::{SemanticLayer, SemanticParams};
use mlmap_traversability::{Coupling, Source, TraversabilityLayer, TraversabilityParams};
use serde::Deserialize;
use serde_yaml_ng::Value;

use crate::config::RawConfig;
use crate::error::{config_error, fail, Result};

/// One entry of the `layers` list.
#[derive(Clone, Debug, Deserialize)]
pub struct LayerSpec {
    #[serde(rename = "type")]
    pub kind: String,
    #[serde(default)]
    pub name: Option<String>,
    /// Per-layer overrides of the global parameters.
    #[serde(flatten)]
    pub params: BTreeMap<String, Value>,
}

/// What a kind's builder gets: its `layers:` entry and the whole configuration.
pub struct Lookup<'a> {
    pub spec: &'a LayerSpec,
    pub cfg: &'a RawConfig,
    /// The entry's `name`, else its kind.
    pub name: String,
    pub compat: Compat,
}

impl Lookup<'_> {
    /// A number from the layer entry, else the global configuration, else `default`.
    pub fn f64(&self, key: &str, default: f64) -> Result<f64> {
        match self.spec.params.get(key) {
            Some(v) => v.as_f64().ok_or_else(|| config_error!("layer `{}`: `{key}` must be a number", self.spec.kind)),
            None => Ok(self.cfg.f64_or(key, default)),
        }
    }
}

/// The class names of the configured label set, if any.
fn class_names(cfg: &RawConfig, num_class: usize) -> Result<Vec<String>> {
    let Some(set) = crate::dataset::label_set(cfg)? else {
        return Ok(Vec::new());
    };
    if set.num_classes() as usize != num_class {
        return Ok(Vec::new());
    }
    Ok((0..num_class as u32).map(|c| set.name(c).unwrap_or("").to_string()).collect())
}

/// How one layer kind is made.
#[derive(Clone, Copy)]
pub struct LayerKind {
    /// The `type:` of its `layers:` entries and the kind saved in map files.
    pub name: &'static str,
    /// Keys its `layers:` entry may set besides `type` and `name`.
    pub keys: &'static [&'static str],
    /// Builds a layer from its entry.
    pub from_config: fn(&Lookup) -> Result<Box<dyn Layer>>,
    /// Rebuilds a layer from a map file's header (its saved parameters).
    pub from_header: fn(&LayerHeader, Compat) -> mlmap_core::Result<Box<dyn Layer>>,
}

/// The layer kinds a map may use.
#[derive(Clone)]
pub struct Registry {
    kinds: Vec<LayerKind>,
}

impl Registry {
    /// The plugins of this workspace: semantic, occupancy, traversability, gaussian.
    pub fn builtin() -> Self {
        Registry {
            kinds: vec![
                LayerKind {
                    name: "semantic",
                    keys: &["num_class", "prior"],
                    from_config: semantic,
                    from_header: |h, compat| Ok(Box::new(SemanticLayer::new(&h.name, saved_params(h)?, compat)?)),
                },
                LayerKind {
                    name: "occupancy",
                    keys: &["free_thresh", "occupied_thresh", "var_thresh", "prior_A", "prior_B"],
                    from_config: occupancy,
                    from_header: |h, compat| Ok(Box::new(OccupancyLayer::new(&h.name, saved_params(h)?, compat)?)),
                },
                LayerKind {
                    name: "traversability",
                    keys: &["prior_A", "prior_B", "sources"],
                    from_config: traversability,
                    from_header: |h, compat| Ok(Box::new(TraversabilityLayer::new(&h.name, saved_params(h)?, compat)?)),
                },
                LayerKind {
                    name: "gaussian",
                    keys: &["field", "mu0", "lambda", "sigma2"],
                    from_config: gaussian,
                    from_header: |h, compat| Ok(Box::new(GaussianLayer::new(&h.name, saved_params(h)?, compat)?)),
                },
            ],
        }
    }

    /// Adds a kind; a name already registered is an error.
    pub fn register(&mut self, kind: LayerKind) -> Result<()> {
        if self.get(kind.name).is_some() {
            fail!("layer type `{}` is registered already", kind.name);
        }
        self.kinds.push(kind);
        Ok(())
    }

    fn get(&self, name: &str) -> Option<&LayerKind> {
        self.kinds.iter().find(|k| k.name == name)
    }

    fn names(&self) -> String {
        self.kinds.iter().map(|k| k.name).collect::<Vec<_>>().join(", ")
    }

    /// The layers a configuration asks for (default: one semantic layer).
    pub fn from_config(&self, cfg: &RawConfig, compat: Compat) -> Result<Vec<Box<dyn Layer>>> {
        let specs: Vec<LayerSpec> = cfg
            .structured("layers")?
            .unwrap_or_else(|| vec![LayerSpec { kind: "semantic".into(), name: None, params: BTreeMap::new() }]);
        specs.iter().map(|s| self.build(s, cfg, compat)).collect()
    }

    fn build(&self, spec: &LayerSpec, cfg: &RawConfig, compat: Compat) -> Result<Box<dyn Layer>> {
        let kind = self
            .get(&spec.kind)
            .ok_or_else(|| config_error!("unknown layer type `{}` (known: {})", spec.kind, self.names()))?;
        if let Some(k) = spec.params.keys().find(|k| !kind.keys.contains(&k.as_str())) {
            fail!("layer `{}`: unknown parameter `{k}` (allowed: {})", spec.kind, kind.keys.join(", "));
        }
        let name = spec.name.clone().unwrap_or_else(|| spec.kind.clone());
        (kind.from_config)(&Lookup { spec, cfg, name, compat })
    }

    /// Rebuilds a layer saved in a map file.
    pub fn from_header(&self, h: &LayerHeader, compat: Compat) -> mlmap_core::Result<Box<dyn Layer>> {
        let kind = self.get(&h.kind).ok_or_else(|| {
            mlmap_core::MapError::layer(&h.name, format!("unknown layer kind `{}` (known: {})", h.kind, self.names()))
        })?;
        (kind.from_header)(h, compat)
    }
}

impl Default for Registry {
    fn default() -> Self {
        Registry::builtin()
    }
}

/// A layer's parameters as saved in a map file, for [`LayerKind::from_header`].
pub fn saved_params<T: for<'de> Deserialize<'de>>(h: &LayerHeader) -> mlmap_core::Result<T> {
    serde_json::from_value(h.params.clone())
        .map_err(|e| mlmap_core::MapError::layer(&h.name, format!("bad saved parameters: {e}")))
}

fn semantic(get: &Lookup) -> Result<Box<dyn Layer>> {
    let num_class = get.f64("num_class", 2.0)? as usize;
    let params = SemanticParams {
        num_class,
        prior: get.f64("prior", 1.0)? as f32,
        class_names: class_names(get.cfg, num_class)?,
    };
    Ok(Box::new(SemanticLayer::new(&get.name, params, get.compat)?))
}

fn occupancy(get: &Lookup) -> Result<Box<dyn Layer>> {
    let d = OccupancyParams::default();
    let params = OccupancyParams {
        free_thresh: get.f64("free_thresh", d.free_thresh as f64)? as f32,
        occupied_thresh: get.f64("occupied_thresh", d.occupied_thresh as f64)? as f32,
        var_thresh: get.f64("var_thresh", d.var_thresh as f64)? as f32,
        prior_a: get.f64("prior_A", d.prior_a as f64)? as f32,
        prior_b: get.f64("prior_B", d.prior_b as f64)? as f32,
    };
    Ok(Box::new(OccupancyLayer::new(&get.name, params, get.compat)?))
}

fn traversability(get: &Lookup) -> Result<Box<dyn Layer>> {
    let name = &get.name;
    let sources = match get.spec.params.get("sources") {
        None => vec![Source::Network],
        Some(Value::Sequence(list)) => {
            list.iter().map(|v| parse_source(v, get.cfg, name)).collect::<Result<Vec<_>>>()?
        }
        Some(_) => fail!("layer `{name}`: `sources` must be a list"),
    };
    let params = TraversabilityParams {
        prior_a: get.f64("prior_A", 1.0)? as f32,
        prior_b: get.f64("prior_B", 1.0)? as f32,
        sources,
    };
    Ok(Box::new(TraversabilityLayer::new(name, params, get.compat)?))
}

/// A Gaussian layer's own keys do not fall back to the global configuration.
fn gaussian(get: &Lookup) -> Result<Box<dyn Layer>> {
    let name = &get.name;
    let field = match get.spec.params.get("field") {
        None => name.clone(),
        Some(v) => v.as_str().ok_or_else(|| config_error!("layer `{name}`: `field` must be a string"))?.to_string(),
    };
    let local = |key: &str, default: f64| -> Result<f64> {
        match get.spec.params.get(key) {
            None => Ok(default),
            Some(v) => v.as_f64().ok_or_else(|| config_error!("layer `{name}`: `{key}` must be a number")),
        }
    };
    let params = GaussianParams {
        field,
        mu0: local("mu0", 0.0)? as f32,
        lambda: local("lambda", 1.0)? as f32,
        sigma2: local("sigma2", 1.0)? as f32,
    };
    Ok(Box::new(GaussianLayer::new(name, params, get.compat)?))
}

fn class_list(v: &Value, what: &str) -> Result<Vec<u32>> {
    let list = v.as_sequence().ok_or_else(|| config_error!("`{what}` must be a list of class ids"))?;
    list.iter()
        .map(|c| c.as_u64().map(|c| c as u32).ok_or_else(|| config_error!("`{what}`: {c:?} is not a class id")))
        .collect()
}

/// Certainty below which a `coupling: confidence` source counts for nothing,
/// unless `certainty_floor` says otherwise: the best on the validation worlds
/// with the trained network (docs/benchmarks.md, "Confidence-weighted coupling").
pub const CERTAINTY_FLOOR: f64 = 0.9;

fn coupling(m: &serde_yaml_ng::Mapping) -> Result<Coupling> {
    let coupling = match m.get("coupling").and_then(Value::as_str) {
        None | Some("sample") => Coupling::Sample,
        Some("expected") => Coupling::Expected,
        Some("confidence") => {
            let floor = match m.get("certainty_floor") {
                None => CERTAINTY_FLOOR,
                Some(v) => v.as_f64().ok_or_else(|| config_error!("`certainty_floor` must be a number"))?,
            };
            Coupling::Confidence { floor: floor as f32 }
        }
        Some(other) => fail!("coupling `{other}`: expected `sample`, `expected` or `confidence`"),
    };
    if m.contains_key("certainty_floor") && !matches!(coupling, Coupling::Confidence { .. }) {
        fail!("`certainty_floor` applies to `coupling: confidence` only");
    }
    Ok(coupling)
}

/// One entry of a traversability layer's `sources`: `network`, or a mapping
/// `{source: semantic, layer, label_set | traversable + untraversable, coupling[, certainty_floor]}`
/// or `{source: gaussian, layer, low, high, coupling[, certainty_floor]}`.
fn parse_source(v: &Value, cfg: &RawConfig, layer: &str) -> Result<Source> {
    if v.as_str() == Some("network") {
        return Ok(Source::Network);
    }
    let m = v.as_mapping().ok_or_else(|| config_error!("layer `{layer}`: a source must be `network` or a mapping"))?;
    let kind = m
        .get("source")
        .and_then(Value::as_str)
        .ok_or_else(|| config_error!("layer `{layer}`: a source needs `source:`"))?;
    let allowed: &[&str] = match kind {
        "network" => &["source"],
        "semantic" => &["source", "layer", "label_set", "traversable", "untraversable", "coupling", "certainty_floor"],
        "gaussian" => &["source", "layer", "low", "high", "coupling", "certainty_floor"],
        other => fail!("layer `{layer}`: unknown source `{other}` (known: network, semantic, gaussian)"),
    };
    for k in m.keys() {
        let k = k.as_str().unwrap_or("?");
        if !allowed.contains(&k) {
            fail!("layer `{layer}`: source `{kind}` has an unknown key `{k}`");
        }
    }
    let str_key = |k: &str| m.get(k).and_then(Value::as_str).map(str::to_string);
    Ok(match kind {
        "network" => Source::Network,
        "semantic" => {
            let explicit = m.contains_key("traversable") || m.contains_key("untraversable");
            let (traversable, untraversable) = if explicit {
                (
                    m.get("traversable").map(|v| class_list(v, "traversable")).transpose()?.unwrap_or_default(),
                    m.get("untraversable").map(|v| class_list(v, "untraversable")).transpose()?.unwrap_or_default(),
                )
            } else {
                // The named label set, else the dataset's own.
                let ls = match str_key("label_set") {
                    Some(set) => crate::dataset::label_set_named(cfg, &set)?,
                    None => crate::dataset::label_set(cfg)?.ok_or_else(|| {
                        config_error!("layer `{layer}`: the semantic source needs class sets: `label_set` or `traversable`/`untraversable`")
                    })?,
                };
                (ls.traversable.clone(), ls.untraversable.clone())
            };
            Source::Semantic {
                layer: str_key("layer").unwrap_or_else(|| "semantic".into()),
                traversable,
                untraversable,
                coupling: coupling(m)?,
            }
        }
        _ => {
            let num = |k: &str| {
                m.get(k)
                    .and_then(Value::as_f64)
                    .ok_or_else(|| config_error!("layer `{layer}`: gaussian source needs a number `{k}`"))
            };
            Source::Gaussian {
                layer: str_key("layer")
                    .ok_or_else(|| config_error!("layer `{layer}`: gaussian source needs `layer`"))?,
                low: num("low")? as f32,
                high: num("high")? as f32,
                coupling: coupling(m)?,
            }
        }
    })
}
