//! Building layers from the configuration and from map files: the one place
//! that knows every plugin.

use std::collections::BTreeMap;

use anyhow::{anyhow, bail, Result};
use mlmap_core::{file::LayerHeader, Compat, Layer};
use mlmap_occupancy::{OccupancyLayer, OccupancyParams};
use mlmap_semantic::{SemanticLayer, SemanticParams};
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
        "occupancy" => &[
            "free_thresh",
            "occupied_thresh",
            "var_thresh",
            "prior_A",
            "prior_B",
        ],
        other => bail!("unknown layer type `{other}` (known: semantic, occupancy)"),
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
            Some(v) => v
                .as_f64()
                .ok_or_else(|| anyhow!("layer `{}`: `{key}` must be a number", self.spec.kind)),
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
    Ok((0..num_class as u32)
        .map(|c| set.name(c).unwrap_or("").to_string())
        .collect())
}

/// The layers a configuration asks for (default: one semantic layer).
pub fn from_config(cfg: &RawConfig, compat: Compat) -> Result<Vec<Box<dyn Layer>>> {
    let specs: Vec<LayerSpec> = cfg.structured("layers")?.unwrap_or_else(|| {
        vec![LayerSpec {
            kind: "semantic".into(),
            name: None,
            params: BTreeMap::new(),
        }]
    });
    specs.iter().map(|s| build(s, cfg, compat)).collect()
}

fn build(spec: &LayerSpec, cfg: &RawConfig, compat: Compat) -> Result<Box<dyn Layer>> {
    let allowed = allowed_keys(&spec.kind)?;
    if let Some(k) = spec.params.keys().find(|k| !allowed.contains(&k.as_str())) {
        bail!(
            "layer `{}`: unknown parameter `{k}` (allowed: {})",
            spec.kind,
            allowed.join(", ")
        );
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
        _ => unreachable!("allowed_keys rejected unknown kinds"),
    })
}

/// Rebuilds a layer saved in a map file.
pub fn from_header(h: &LayerHeader, compat: Compat) -> mlmap_core::Result<Box<dyn Layer>> {
    let bad = |e: serde_json::Error| {
        mlmap_core::MapError::layer(&h.name, format!("bad saved parameters: {e}"))
    };
    Ok(match h.kind.as_str() {
        "semantic" => Box::new(SemanticLayer::new(
            &h.name,
            serde_json::from_value(h.params.clone()).map_err(bad)?,
            compat,
        )?),
        "occupancy" => Box::new(OccupancyLayer::new(
            &h.name,
            serde_json::from_value(h.params.clone()).map_err(bad)?,
            compat,
        )?),
        other => {
            return Err(mlmap_core::MapError::layer(
                &h.name,
                format!("unknown layer kind `{other}`"),
            ))
        }
    })
}
