//! What the original executables build from a configuration without
//! `layers:`, so that the original's own method and dataset files give the
//! original's maps (`../shared/spec/reference-behaviour.md` §1.7, §2.1–§2.4).
//!
//! The MultiLayerMapping executables always run semantics and traversability
//! with the coupling. mlmap keeps the two traversability estimates apart, as
//! the paper draws them: `traversability` (the network's labels) and
//! `semantic_traversability` (the network's labels plus pseudo-measurements
//! sampled from the semantic posterior, the paper's Algorithm 1; the original
//! folds both into one Beta, which is this layer). The static node, whose
//! scans have labels only, has no `traversability` layer, as the original
//! draws none. The class sets of the
//! coupling come from the configuration's label set; without one, from the
//! set of the original's experiment for that executable (the toy sets for the
//! static node, the Cassie sets otherwise, which are the ones active in the
//! original's code). The LA3DM executables build one occupancy layer.
//!
//! Parameters the configuration leaves out keep the original code defaults,
//! which are mlmap's own defaults (`map_params`, the layer builders), except
//! where an executable differs: the static node has 4 classes, its Dirichlet
//! prior is `prior_A`, and its marker topic is always `/semantic_map`.

use std::fmt;
use std::str::FromStr;

use crate::config::RawConfig;
use crate::error::{config_error, Result};

/// An executable of the original whose behaviour a configuration gets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Executable {
    /// MultiLayerMapping's static PCD node (`bgkoctomap_semantics_node`).
    SemanticsStatic,
    Kitti,
    TartanAir,
    Cassie,
    /// LA3DM's static PCD node and server (`bgkoctomap_static_node`, `la3dm_server`).
    Occupancy,
}

impl Executable {
    /// Every executable, with the name `mlmap run --original` takes.
    pub const ALL: [(&'static str, Executable); 6] = [
        ("bgkoctomap_semantics_node", Executable::SemanticsStatic),
        ("kitti_node", Executable::Kitti),
        ("tartanair_node", Executable::TartanAir),
        ("cassie_node", Executable::Cassie),
        ("bgkoctomap_static_node", Executable::Occupancy),
        ("la3dm_server", Executable::Occupancy),
    ];

    fn is_multilayer(self) -> bool {
        self != Executable::Occupancy
    }
}

impl FromStr for Executable {
    type Err = crate::Error;

    fn from_str(s: &str) -> Result<Self> {
        let found = Executable::ALL.iter().find(|(name, _)| *name == s).map(|(_, e)| *e);
        found.ok_or_else(|| {
            let names: Vec<&str> = Executable::ALL.iter().map(|(n, _)| *n).collect();
            config_error!("unknown original executable `{s}` (known: {})", names.join(", "))
        })
    }
}

impl fmt::Display for Executable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = Executable::ALL.iter().find(|(_, e)| e == self).map_or("?", |(n, _)| n);
        f.write_str(name)
    }
}

/// The toy experiment's class sets (the static node's scene): class 1 traversable.
const TOY_SETS: &str = "traversable: [1], untraversable: [2, 3]";

/// Fills in what `exe` builds where `cfg` does not say: its layer set (when
/// there is no `layers:`) and the parameters in which it differs from the
/// code defaults. Returns the YAML that was added, for logs.
pub fn apply(cfg: &mut RawConfig, exe: Executable) -> Result<String> {
    let mut added = String::new();
    if exe == Executable::SemanticsStatic {
        if !cfg.has("num_class") {
            added += "num_class: 4\n";
        }
        if !cfg.has("prior") {
            added += &format!("prior: {}\n", cfg.f64_or("prior_A", 1.0));
        }
        // The original static node never reads `topic` (the method file's is LA3DM's).
        added += "topic: /semantic_map\n";
    }
    if !cfg.has("layers") {
        added += &layers(cfg, exe)?;
    }
    if !added.is_empty() {
        cfg.load_str(&added, &format!("the defaults of the original {exe}"))?;
    }
    Ok(added)
}

fn layers(cfg: &RawConfig, exe: Executable) -> Result<String> {
    if !exe.is_multilayer() {
        return Ok("layers: [{type: occupancy}]\n".into());
    }
    let sets = if crate::dataset::label_set(cfg)?.is_some() {
        String::new()
    } else if exe == Executable::SemanticsStatic {
        format!(", {TOY_SETS}")
    } else {
        let classes = cfg.i64_or("num_class", 2);
        if classes < 14 {
            return Err(config_error!(
                "the original {exe} couples semantics to traversability with the Cassie classes (14), but \
                 num_class is {classes}: set `label_set` (or give `layers:`)"
            ));
        }
        ", label_set: nclt".into()
    };
    // The static node's scans carry labels only, and it draws no network traversability.
    let network = if exe == Executable::SemanticsStatic {
        ""
    } else {
        "  - {type: traversability, name: traversability, sources: [network]}\n"
    };
    Ok(format!(
        "layers:\n  - {{type: semantic}}\n{network}  - {{type: traversability, name: semantic_traversability, \
         sources: [network, {{source: semantic, layer: semantic, coupling: sample{sets}}}]}}\n"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::setup::new_map;

    fn config(text: &str) -> RawConfig {
        let mut cfg = RawConfig::default();
        cfg.load_str(text, "test").unwrap();
        cfg
    }

    #[test]
    fn multilayer_executables_build_semantics_and_both_traversabilities() {
        let mut cfg = config("num_class: 14\nprior: 0.001\n");
        apply(&mut cfg, Executable::Cassie).unwrap();
        let map = new_map(&cfg).unwrap();
        assert_eq!(map.layer_names(), ["semantic", "traversability", "semantic_traversability"]);
        assert_eq!(map.layer("semantic_traversability").unwrap().0.reads(), ["semantic"]);
    }

    #[test]
    fn static_node_has_four_classes_prior_a_and_the_fixed_topic() {
        let mut cfg = config("prior_A: 0.001\ntopic: /occupied_cells_vis_array\n");
        apply(&mut cfg, Executable::SemanticsStatic).unwrap();
        assert_eq!(cfg.i64_or("num_class", 0), 4);
        assert_eq!(cfg.f64_or("prior", 0.0), 0.001);
        assert_eq!(cfg.str_or("topic", ""), "/semantic_map");
        let map = new_map(&cfg).unwrap();
        assert_eq!(map.layer_names(), ["semantic", "semantic_traversability"]);
        assert_eq!(map.layer("semantic").unwrap().0.channels(), 4);
    }

    #[test]
    fn given_layers_and_parameters_win() {
        let mut cfg = config("num_class: 6\nprior: 0.5\nlayers: [{type: semantic}]\n");
        apply(&mut cfg, Executable::SemanticsStatic).unwrap();
        assert_eq!(cfg.i64_or("num_class", 0), 6);
        assert_eq!(cfg.f64_or("prior", 0.0), 0.5);
        assert_eq!(new_map(&cfg).unwrap().layer_names(), ["semantic"]);
    }

    #[test]
    fn too_few_classes_for_the_cassie_sets_is_an_error_naming_label_set() {
        let mut cfg = RawConfig::default();
        let e = apply(&mut cfg, Executable::Kitti).unwrap_err().to_string();
        assert!(e.contains("label_set") && e.contains("num_class is 2"), "{e}");
    }

    #[test]
    fn occupancy_executables_build_one_occupancy_layer() {
        let mut cfg = RawConfig::default();
        apply(&mut cfg, "la3dm_server".parse().unwrap()).unwrap();
        assert_eq!(new_map(&cfg).unwrap().layer_names(), ["occupancy"]);
        assert!("bogus_node".parse::<Executable>().unwrap_err().to_string().contains("kitti_node"));
    }
}
