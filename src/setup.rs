//! From a configuration to map parameters and a map; loading and saving maps.

use std::path::Path;

use crate::error::{config_error, fail, Error, Result};
use mlmap_core::{Compat, Geometry, Map, MapParams, PrepareParams, SparseKernel};

use crate::config::RawConfig;
use crate::layers::Registry;

/// Map-wide parameters with the original names and code defaults.
pub fn map_params(cfg: &RawConfig) -> Result<MapParams> {
    let compat: Compat = cfg.str_or("compat", "exact").parse().map_err(|e| config_error!("parameter `compat`: {e}"))?;
    let block_depth = cfg.i64_or("block_depth", 4);
    let geometry = Geometry::new(cfg.f64_or("resolution", 0.1), u32::try_from(block_depth).unwrap_or(0))?;
    let kernel = SparseKernel::new(cfg.f64_or("sf2", 1.0), cfg.f64_or("ell", 1.0))?;
    let prepare = PrepareParams {
        ds_resolution: cfg.f64_or("ds_resolution", 0.1),
        free_resolution: cfg.f64_or("free_resolution", 0.5),
        max_range: cfg.f64_or("max_range", -1.0),
        compat,
        free_space: cfg
            .str_or("free_space", "points")
            .parse()
            .map_err(|e| config_error!("parameter `free_space`: {e}"))?,
    };
    prepare.validate()?;
    Ok(MapParams { geometry, kernel, prepare, seed: cfg.i64_or("seed", 0) as u64 })
}

/// Puts `map` in the bounded memory `memory_radius` / `memory_evicted` ask
/// for, its spill file in `dir`; nothing when `memory_radius` is unset or ≤ 0.
/// An error if the radius does not cover a scan's reach on `map`.
pub fn bound_memory(cfg: &RawConfig, map: &mut Map, dir: &Path) -> Result<()> {
    let radius = cfg.f64_or("memory_radius", -1.0);
    if radius.is_nan() {
        return Err(config_error!("parameter `memory_radius`: is NaN"));
    }
    if radius <= 0.0 {
        return Ok(());
    }
    let evicted = match cfg.str_or("memory_evicted", "spill") {
        "spill" => mlmap_core::Evicted::Spill,
        "drop" => mlmap_core::Evicted::Drop,
        other => return Err(config_error!("parameter `memory_evicted`: `{other}` (spill | drop)")),
    };
    let spill = mlmap_core::Spill::new(radius, evicted, dir)?;
    map.bound_memory(spill)?;
    Ok(())
}

/// The configuration's own warnings (deprecated or ignored keys) and those
/// of its map parameters ([`MapParams::warnings`]), for the CLI and the nodes
/// to print before any work.
pub fn warnings(cfg: &RawConfig) -> Vec<String> {
    let mut all = cfg.warnings.clone();
    if let Ok(params) = map_params(cfg) {
        all.extend(params.warnings());
    }
    all.extend(crate::dataset::keys_of_other_formats(cfg));
    all
}

/// An empty map with the configured layers of the built-in kinds.
pub fn new_map(cfg: &RawConfig) -> Result<Map> {
    new_map_with(cfg, &Registry::builtin())
}

/// An empty map whose layers may be of any kind in `registry`.
pub fn new_map_with(cfg: &RawConfig, registry: &Registry) -> Result<Map> {
    let params = map_params(cfg)?;
    let layers = registry.from_config(cfg, params.compat())?;
    Ok(Map::new(params, layers)?)
}

/// Loads a `.mlmap` file with layers of the built-in kinds.
pub fn load_map(path: &Path) -> Result<Map> {
    load_map_with(path, &Registry::builtin())
}

/// Loads a `.mlmap` file whose layers may be of any kind in `registry`.
pub fn load_map_with(path: &Path, registry: &Registry) -> Result<Map> {
    let bytes = std::fs::read(path).map_err(|source| Error::Read { what: "map", path: path.to_path_buf(), source })?;
    map_from_bytes(&bytes, path, registry)
}

/// A map from the bytes of a `.mlmap` file.
pub fn load_map_from_bytes(bytes: &[u8]) -> Result<Map> {
    map_from_bytes(bytes, Path::new("<memory>"), &Registry::builtin())
}

fn map_from_bytes(bytes: &[u8], path: &Path, registry: &Registry) -> Result<Map> {
    let file = mlmap_core::file::from_bytes(bytes, path)?;
    let compat = file.header.params.compat();
    let in_file = |e: mlmap_core::MapError| mlmap_core::MapError::File {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    let layers = file
        .header
        .layers
        .iter()
        .map(|h| registry.from_header(h, compat).map_err(in_file))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Map::from_parts(file.header.params, layers, file.grids, file.header.scans)?)
}

/// Saves a map atomically.
pub fn save_map(map: &Map, path: &Path) -> Result<()> {
    mlmap_core::file::save(map, path)?;
    Ok(())
}

/// What differs between two maps' parameters and layers (names, kinds,
/// parameters), one sentence each; empty when one can continue or be added
/// to the other. `a` and `b` name the two in the sentences.
pub fn differences(first: &Map, second: &Map, a: &str, b: &str) -> Vec<String> {
    let mut out = Vec::new();
    let (p, q) = (serde_json::to_value(first.params()).ok(), serde_json::to_value(second.params()).ok());
    if let (Some(serde_json::Value::Object(p)), Some(serde_json::Value::Object(q))) = (p, q) {
        for (k, v) in &p {
            if q.get(k) != Some(v) {
                out.push(format!("map parameter `{k}`: {a} has {v}, {b} {}", q[k]));
            }
        }
    }
    let layers = |m: &Map| -> Vec<(String, String, serde_json::Value)> {
        m.layers().map(|(l, _)| (l.name().to_string(), l.kind().to_string(), l.params())).collect()
    };
    let (have, want) = (layers(first), layers(second));
    if have.iter().map(|l| (&l.0, &l.1)).ne(want.iter().map(|l| (&l.0, &l.1))) {
        let names = |ls: &[(String, String, serde_json::Value)]| {
            ls.iter().map(|(n, k, _)| format!("{n} ({k})")).collect::<Vec<_>>().join(", ")
        };
        out.push(format!("layers: {a} has {}, {b} {}", names(&have), names(&want)));
    } else {
        for ((name, _, p), (_, _, q)) in have.iter().zip(&want) {
            if p != q {
                out.push(format!("layer `{name}`: {a} has parameters {p}, {b} {q}"));
            }
        }
    }
    out
}

/// Loads the map at `path` to continue it with the configuration `cfg`: its
/// map parameters and layers (names, kinds, parameters) must be the ones `cfg`
/// builds, or the error lists each difference.
pub fn resume_map_with(cfg: &RawConfig, path: &Path, registry: &Registry) -> Result<Map> {
    let saved = load_map_with(path, registry)?;
    let fresh = new_map_with(cfg, registry)?;
    let differences = differences(&saved, &fresh, "the map", "the configuration");
    if !differences.is_empty() {
        fail!("cannot continue {} with this configuration: {}", path.display(), differences.join("; "));
    }
    Ok(saved)
}

/// The sum of the maps at `paths` (BKI statistics without the prior add, so
/// maps of disjoint scan sets give the map of all of them, up to float
/// summation order, for layers whose evidence does not read the map). All
/// must have the first's parameters and layers, or the error names the file
/// and each difference.
pub fn merge_maps(paths: &[&Path]) -> Result<Map> {
    let Some((first, rest)) = paths.split_first() else { fail!("nothing to merge: no map given") };
    let mut sum = load_map(first)?;
    for path in rest {
        let map = load_map(path)?;
        let differences = differences(&sum, &map, &first.display().to_string(), &path.display().to_string());
        if !differences.is_empty() {
            fail!("cannot merge {} into {}: {}", path.display(), first.display(), differences.join("; "));
        }
        sum.merge(&map)?;
    }
    Ok(sum)
}

/// As [`resume_map_with`], with the built-in layer kinds.
pub fn resume_map(cfg: &RawConfig, path: &Path) -> Result<Map> {
    resume_map_with(cfg, path, &Registry::builtin())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::load;
    use mlmap_datasets::TartanAirLayout;

    /// Every shipped dataset file, alone and after the original method file, gives valid map
    /// parameters and layers; its label set and TartanAir options resolve where it names them.
    #[test]
    fn every_shipped_dataset_config_gives_a_valid_map() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let method = root.join("config/methods/bgkoctomap.yaml");
        let mut files: Vec<_> = std::fs::read_dir(root.join("config/datasets"))
            .expect("config/datasets exists")
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
            .collect();
        files.sort();
        assert!(files.len() >= 16, "only {} dataset files", files.len());
        for file in &files {
            for method in [None, Some(method.as_path())] {
                let cfg = load(method, Some(file), &[]).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
                let warnings = warnings(&cfg);
                assert!(warnings.is_empty(), "{}: {warnings:?}", file.display());
                map_params(&cfg).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
                new_map(&cfg).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
                if cfg.has("label_set") {
                    crate::dataset::label_set(&cfg).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
                }
            }
        }
    }

    #[test]
    fn free_space_is_points_by_default_dense_on_request_and_never_under_la3dm() {
        let params = |sets: &[&str]| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            map_params(&load(None, None, &sets).unwrap())
        };
        assert_eq!(params(&[]).unwrap().prepare.free_space, mlmap_core::FreeSpace::Points);
        assert_eq!(params(&["free_space=dense"]).unwrap().prepare.free_space, mlmap_core::FreeSpace::Dense);
        let e = params(&["free_space=rays"]).unwrap_err().to_string();
        assert!(e.contains("free_space") && e.contains("points | dense"), "{e}");
        let e = params(&["free_space=dense", "compat=la3dm"]).unwrap_err().to_string();
        assert!(e.contains("compat: exact"), "{e}");
        // The default is not written to map files, so their bytes stay as they were.
        let json = serde_json::to_string(&params(&[]).unwrap()).unwrap();
        assert!(!json.contains("free_space"), "{json}");
        assert!(serde_json::to_string(&params(&["free_space=dense"]).unwrap()).unwrap().contains("\"dense\""));
    }

    #[test]
    fn implausible_scales_are_warned_about_and_plausible_ones_not() {
        let warned = |sets: &[&str]| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            warnings(&load(None, None, &sets).unwrap()).join("\n")
        };
        assert_eq!(warned(&["resolution=0.1", "ell=0.2"]), "");
        assert!(warned(&["ell=1e-9"]).contains("under half the resolution 0.1 m"));
        assert!(warned(&["resolution=1e4"]).contains("resolution 10000 m: cells larger than 10 m"));
        assert!(warned(&["resolution=0.01", "ell=1"]).contains("mapping will be slow"));
    }

    #[test]
    fn the_original_tartanair_configs_read_the_original_layout() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/datasets");
        let cases = [
            ("tartanair_abandonedfactory_easyp000", 256, 2000, "seg_left", "traversability_gt"),
            ("tartanair_abandonedfactory_easyp001", 256, 399, "semantic_pred", "traversability_pred"),
            ("tartanair_neighborhood_easyp005", 18, 687, "semantic_pred", "traversability_pred"),
        ];
        for (name, num_class, scan_num, semantic, traversability) in cases {
            let cfg = load(None, Some(&root.join(format!("{name}.yaml"))), &[]).unwrap();
            assert_eq!(cfg.i64_or("num_class", 0), num_class, "{name}");
            let o = crate::dataset::tartanair_camera(&cfg).unwrap();
            assert_eq!(o.layout, TartanAirLayout::Original, "{name}");
            assert_eq!((o.fx, o.fy, o.cx, o.cy, o.depth_scaling), (320.0, 320.0, 320.0, 240.0, 2000.0), "{name}");
            assert_eq!(o.scan_num, Some(scan_num), "{name}");
            assert_eq!(o.semantic_folder.as_deref(), Some(semantic), "{name}");
            assert_eq!(o.traversability_folder.as_deref(), Some(traversability), "{name}");
            assert_eq!(map_params(&cfg).unwrap().prepare.max_range, 15.0, "{name}");
        }
    }
}
