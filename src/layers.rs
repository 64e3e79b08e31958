//! Building layers from the configuration and from map files: the one place
//! that knows every plugin.

use std::collections::BTreeMap;

use anyhow::{anyhow, bail, Result};
use mlmap_core::{file::LayerHeader, Compat, Layer};
use mlmap_gaussian::{GaussianLayer, GaussianParams};
use mlmap_occupancy::{OccupancyLayer, OccupancyParams};
use mlmap_semantic::{SemanticLayer, SemanticParams};
use mlmap_traversability::{Coupling, Source, TraversabilityLayer, TraversabilityParams};
use serde::Deserialize;
use serde_yaml_ng::Value;

use crate::config::RawConfig;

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

/// Parameters a layer kind accepts in its `layers` entry.
fn allowed_keys(kind: &str) -> Result<&'static [&'static str]> {
    Ok(match kind {
        "semantic" => &["num_class", "prior"],
        "occupancy" => &["free_thresh", "occupied_thresh", "var_thresh", "prior_A", "prior_B"],
        "traversability" => &["prior_A", "prior_B", "sources"],
        "gaussian" => &["field", "mu0", "lambda", "sigma2"],
        other => bail!("unknown layer type `{other}` (known: semantic, occupancy, traversability, gaussian)"),
    })
}

/// A value from the layer entry, else the global configuration, else `default`.
struct Lookup<'a> {
    spec: &'a LayerSpec,
    cfg: &'a RawConfig,
}

impl Lookup<'_> {
    fn f64(&self, key: &str, default: f64) -> Result<f64> {
        match self.spec.params.get(key) {
            Some(v) => v.as_f64().ok_or_else(|| anyhow!("layer `{}`: `{key}` must be a number", self.spec.kind)),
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

/// The layers a configuration asks for (default: one semantic layer).
pub fn from_config(cfg: &RawConfig, compat: Compat) -> Result<Vec<Box<dyn Layer>>> {
    let specs: Vec<LayerSpec> = cfg
        .structured("layers")?
        .unwrap_or_else(|| vec![LayerSpec { kind: "semantic".into(), name: None, params: BTreeMap::new() }]);
    specs.iter().map(|s| build(s, cfg, compat)).collect()
}

fn build(spec: &LayerSpec, cfg: &RawConfig, compat: Compat) -> Result<Box<dyn Layer>> {
    let allowed = allowed_keys(&spec.kind)?;
    if let Some(k) = spec.params.keys().find(|k| !allowed.contains(&k.as_str())) {
        bail!("layer `{}`: unknown parameter `{k}` (allowed: {})", spec.kind, allowed.join(", "));
    }
    let name = spec.name.clone().unwrap_or_else(|| spec.kind.clone());
    let get = Lookup { spec, cfg };
    Ok(match spec.kind.as_str() {
        "semantic" => {
            let num_class = get.f64("num_class", 2.0)? as usize;
            let params = SemanticParams {
                num_class,
                prior: get.f64("prior", 1.0)? as f32,
                class_names: class_names(cfg, num_class)?,
            };
            Box::new(SemanticLayer::new(&name, params, compat)?)
        }
        "occupancy" => {
            let d = OccupancyParams::default();
            let params = OccupancyParams {
                free_thresh: get.f64("free_thresh", d.free_thresh as f64)? as f32,
                occupied_thresh: get.f64("occupied_thresh", d.occupied_thresh as f64)? as f32,
                var_thresh: get.f64("var_thresh", d.var_thresh as f64)? as f32,
                prior_a: get.f64("prior_A", d.prior_a as f64)? as f32,
                prior_b: get.f64("prior_B", d.prior_b as f64)? as f32,
            };
            Box::new(OccupancyLayer::new(&name, params, compat)?)
        }
        "traversability" => {
            let sources = match spec.params.get("sources") {
                None => vec![Source::Network],
                Some(Value::Sequence(list)) => {
                    list.iter().map(|v| parse_source(v, cfg, &name)).collect::<Result<Vec<_>>>()?
                }
                Some(_) => bail!("layer `{name}`: `sources` must be a list"),
            };
            let params = TraversabilityParams {
                prior_a: get.f64("prior_A", 1.0)? as f32,
                prior_b: get.f64("prior_B", 1.0)? as f32,
                sources,
            };
            Box::new(TraversabilityLayer::new(&name, params, compat)?)
        }
        "gaussian" => {
            let field = match spec.params.get("field") {
                None => name.clone(),
                Some(v) => v.as_str().ok_or_else(|| anyhow!("layer `{name}`: `field` must be a string"))?.to_string(),
            };
            let local = |key: &str, default: f64| -> Result<f64> {
                match spec.params.get(key) {
                    None => Ok(default),
                    Some(v) => v.as_f64().ok_or_else(|| anyhow!("layer `{name}`: `{key}` must be a number")),
                }
            };
            let params = GaussianParams {
                field,
                mu0: local("mu0", 0.0)? as f32,
                lambda: local("lambda", 1.0)? as f32,
                sigma2: local("sigma2", 1.0)? as f32,
            };
            Box::new(GaussianLayer::new(&name, params, compat)?)
        }
        _ => unreachable!("allowed_keys rejected unknown kinds"),
    })
}

fn class_list(v: &Value, what: &str) -> Result<Vec<u32>> {
    let list = v.as_sequence().ok_or_else(|| anyhow!("`{what}` must be a list of class ids"))?;
    list.iter()
        .map(|c| c.as_u64().map(|c| c as u32).ok_or_else(|| anyhow!("`{what}`: {c:?} is not a class id")))
        .collect()
}

fn coupling(m: &serde_yaml_ng::Mapping) -> Result<Coupling> {
    match m.get("coupling").and_then(Value::as_str) {
        None | Some("sample") => Ok(Coupling::Sample),
        Some("expected") => Ok(Coupling::Expected),
        Some(other) => bail!("coupling `{other}`: expected `sample` or `expected`"),
    }
}

/// One entry of a traversability layer's `sources`: `network`, or a mapping
/// `{source: semantic, layer, label_set | traversable + untraversable, coupling}`
/// or `{source: gaussian, layer, low, high, coupling}`.
fn parse_source(v: &Value, cfg: &RawConfig, layer: &str) -> Result<Source> {
    if v.as_str() == Some("network") {
        return Ok(Source::Network);
    }
    let m = v.as_mapping().ok_or_else(|| anyhow!("layer `{layer}`: a source must be `network` or a mapping"))?;
    let kind =
        m.get("source").and_then(Value::as_str).ok_or_else(|| anyhow!("layer `{layer}`: a source needs `source:`"))?;
    let allowed: &[&str] = match kind {
        "network" => &["source"],
        "semantic" => &["source", "layer", "label_set", "traversable", "untraversable", "coupling"],
        "gaussian" => &["source", "layer", "low", "high", "coupling"],
        other => bail!("layer `{layer}`: unknown source `{other}` (known: network, semantic, gaussian)"),
    };
    for k in m.keys() {
        let k = k.as_str().unwrap_or("?");
        if !allowed.contains(&k) {
            bail!("layer `{layer}`: source `{kind}` has an unknown key `{k}`");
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
                        anyhow!("layer `{layer}`: the semantic source needs class sets: `label_set` or `traversable`/`untraversable`")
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
                    .ok_or_else(|| anyhow!("layer `{layer}`: gaussian source needs a number `{k}`"))
            };
            Source::Gaussian {
                layer: str_key("layer").ok_or_else(|| anyhow!("layer `{layer}`: gaussian source needs `layer`"))?,
                low: num("low")? as f32,
                high: num("high")? as f32,
                coupling: coupling(m)?,
            }
        }
    })
}

/// Rebuilds a layer saved in a map file.
pub fn from_header(h: &LayerHeader, compat: Compat) -> mlmap_core::Result<Box<dyn Layer>> {
    fn params<T: for<'de> serde::Deserialize<'de>>(h: &LayerHeader) -> mlmap_core::Result<T> {
        serde_json::from_value(h.params.clone())
            .map_err(|e| mlmap_core::MapError::layer(&h.name, format!("bad saved parameters: {e}")))
    }
    Ok(match h.kind.as_str() {
        "semantic" => Box::new(SemanticLayer::new(&h.name, params(h)?, compat)?),
        "occupancy" => Box::new(OccupancyLayer::new(&h.name, params(h)?, compat)?),
        "traversability" => Box::new(TraversabilityLayer::new(&h.name, params(h)?, compat)?),
        "gaussian" => Box::new(GaussianLayer::new(&h.name, params(h)?, compat)?),
        other => return Err(mlmap_core::MapError::layer(&h.name, format!("unknown layer kind `{other}`"))),
    })
}
