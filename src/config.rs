//! Original-style YAML configuration: a method file and a dataset file with
//! the original parameter names (dataset values win), then `--set key=value`
//! overrides. Every key is checked against the table below: an unknown key is
//! an error naming it and its file; a value of the wrong type in a file falls
//! back to the default with a warning, as roscpp's typed lookups do (the
//! original `free_thresh: "free_thresh"`), while a bad `--set` is an error.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::{config_error, fail, Error, Result};
use serde::Deserialize;
use serde_yaml_ng::{Mapping, Value};

/// Expected type of a parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ty {
    Float,
    Int,
    Bool,
    Str,
    /// Structured values (lists, mappings) checked by their own parser.
    Any,
}

/// Every key mlmap accepts, with its type and what reads it.
const KEYS: &[(&str, Ty, &str)] = &[
    // Map and kernel.
    ("resolution", Ty::Float, "cell edge (m)"),
    ("block_depth", Ty::Int, "octree depth of a block; a block has 2^(block_depth-1) cells per axis"),
    ("sf2", Ty::Float, "kernel signal variance"),
    ("ell", Ty::Float, "kernel length scale (m)"),
    ("free_resolution", Ty::Float, "spacing of free-space samples along a beam (m); dense: 1/evidence per metre"),
    ("free_space", Ty::Str, "points (samples every free_resolution, the original's) | dense (whole beams)"),
    ("ds_resolution", Ty::Float, "voxel downsampling leaf (m); < 0 disables"),
    ("max_range", Ty::Float, "hits farther than this are dropped (m); < 0 disables"),
    ("compat", Ty::Str, "exact | la3dm"),
    ("seed", Ty::Int, "seed of sampled pseudo-measurements"),
    ("memory_radius", Ty::Float, "bounded memory: blocks farther than this from the sensor leave RAM (m); <= 0: off"),
    ("memory_evicted", Ty::Str, "bounded memory: spill (to a file beside the map, restored on return) | drop (local map)"),
    ("layers", Ty::Any, "the map's layers (mlmap extension); default: one semantic layer"),
    // Semantic layer.
    ("num_class", Ty::Int, "number of classes including class 0 = free"),
    ("prior", Ty::Float, "Dirichlet prior of every class"),
    ("traversability_from_labels", Ty::Bool, "derive per-point traversability from the labels"),
    // Beta layers.
    ("prior_A", Ty::Float, "Beta prior α"),
    ("prior_B", Ty::Float, "Beta prior β"),
    ("free_thresh", Ty::Float, "occupancy below this is FREE"),
    ("occupied_thresh", Ty::Float, "occupancy above this is OCCUPIED"),
    ("var_thresh", Ty::Float, "occupancy variance above this is UNKNOWN"),
    // Dataset.
    ("format", Ty::Str, "pcd | semantickitti | kitti | synthetic | tartanair | rgbd | rosbag"),
    ("dir", Ty::Str, "data folder (relative paths: from the YAML file's folder)"),
    ("prefix", Ty::Str, "PCD file prefix: <dir>/<prefix>_<i>.pcd"),
    ("scan_num", Ty::Int, "number of scans"),
    ("input_data_prefix", Ty::Str, "SemanticKITTI point folder in the sequence folder (default velodyne/)"),
    ("input_label_prefix", Ty::Str, "SemanticKITTI input label folder"),
    ("gt_label_prefix", Ty::Str, "SemanticKITTI ground-truth label folder"),
    ("lidar_pose_file", Ty::Str, "SemanticKITTI pose file in the sequence folder (default poses.txt)"),
    ("bag", Ty::Str, "format: rosbag: the .bag file (relative paths: from the YAML file's folder)"),
    ("cloud_topic", Ty::Str, "format: rosbag: the PointCloud2 topic (default: the only one)"),
    ("pose_topic", Ty::Str, "format: rosbag: the PoseStamped topic of the sensor poses (default: the only one)"),
    (
        "pose_tolerance",
        Ty::Float,
        "format: rosbag: largest stamp difference between a cloud and its pose (s, default 0.2)",
    ),
    ("label_set", Ty::Str, "label set file (config/labels/*.yaml) or a built-in name"),
    (
        "evaluation_map",
        Ty::Str,
        "SemanticKITTI: the label set's evaluation map that reads the ground truth (default | original | ...)",
    ),
    ("synthetic", Ty::Any, "synthetic world configuration"),
    // Read by the original nodes; accepted here, used by the ROS nodes or ignored offline.
    ("topic", Ty::Str, "marker topic (ROS)"),
    ("topic_free", Ty::Str, "free-cell marker topic (ROS)"),
    ("topic2", Ty::Str, "free-cell marker topic (ROS, static node)"),
    ("static_frame", Ty::Str, "fixed frame for TF lookups (ROS)"),
    ("min_z", Ty::Float, "colour map lower bound (ROS markers)"),
    ("max_z", Ty::Float, "colour map upper bound (ROS markers)"),
    ("original_size", Ty::Bool, "unused by the original"),
    ("predict", Ty::Bool, "unused by the original"),
    ("query", Ty::Bool, "S-BKI: query scans for evaluation"),
    ("visualize", Ty::Bool, "S-BKI: publish markers"),
    ("evaluation_result_prefix", Ty::Str, "S-BKI evaluation output folder"),
    ("fx", Ty::Float, "camera intrinsics"),
    ("fy", Ty::Float, "camera intrinsics"),
    ("cx", Ty::Float, "camera intrinsics"),
    ("cy", Ty::Float, "camera intrinsics"),
    ("depth_scaling", Ty::Float, "depth image units per metre"),
    ("traversability_img_folder", Ty::Str, "traversability label folder"),
    ("semantic_img_folder", Ty::Str, "semantic label folder"),
    ("stride", Ty::Int, "camera datasets: back-project every stride-th row and column"),
    (
        "tartanair_layout",
        Ty::Str,
        "format: tartanair: original (the original tartanair_node's PNG layout) | raw | auto (default: by the depth files)",
    ),
    // Camera front end (src/segmented.rs).
    ("model", Ty::Str, "camera datasets: ONNX segmentation network that labels every RGB frame"),
    ("model_threads", Ty::Int, "onnxruntime intra-op threads for `model` (0 = its default)"),
    // ROS nodes (mlmap extensions; see nodes/).
    ("frame_id", Ty::Str, "map frame: markers are drawn in it and clouds are transformed into it (ROS)"),
    ("sensor_frame", Ty::Str, "frame whose origin is the sensor position (ROS; default: the cloud's frame)"),
    ("tf_timeout", Ty::Float, "seconds to wait for a transform (ROS)"),
    ("tf_tolerance", Ty::Float, "seconds a stamp may lie outside TF's samples and take the nearest (ROS; 0 = strict)"),
    ("publish_period", Ty::Float, "least seconds between marker updates; 0 = after every cloud (ROS)"),
    ("octomap_period", Ty::Float, "least seconds between octomap_binary / octomap_full messages (ROS)"),
    ("map_file", Ty::Str, "where ~save_map and autosaves write the native map (ROS)"),
    ("autosave_period", Ty::Float, "seconds between saves of a changed map to map_file; 0 = none (ROS)"),
    ("resume", Ty::Any, "true: continue map_file if it exists; a path: continue that map (ROS)"),
    ("octomap_file", Ty::Str, "where ~save_map writes an OctoMap .bt/.ot as well; empty = none (ROS)"),
    ("min_translation", Ty::Float, "server: skip clouds taken less than this far from the last one (m, ROS)"),
    ("min_rotation", Ty::Float, "server: ... and turned less than this (rad, ROS)"),
    ("scalar_fields", Ty::Any, "PointCloud2 fields read as named scalar channels (ROS; default: Gaussian layer names)"),
];

/// Whether `key` is a parameter mlmap knows.
pub fn is_known(key: &str) -> bool {
    key_type(key).is_some()
}

fn key_type(key: &str) -> Option<Ty> {
    KEYS.iter().find(|(k, _, _)| *k == key).map(|(_, t, _)| *t)
}

fn type_ok(ty: Ty, v: &Value) -> bool {
    match ty {
        Ty::Float => v.as_f64().is_some(),
        Ty::Int => v.as_i64().is_some(),
        Ty::Bool => v.as_bool().is_some(),
        Ty::Str => v.is_string(),
        Ty::Any => true,
    }
}

/// One merged configuration: values with the file they came from.
#[derive(Clone, Debug, Default)]
pub struct RawConfig {
    values: BTreeMap<String, (Value, Origin)>,
    pub warnings: Vec<String>,
    /// Each value that replaced a different one from an earlier source: which won and why.
    pub overrides: Vec<String>,
}

/// Keys read only by the ROS nodes, or by no one: reported as such, never silently dropped.
const NOT_USED_OFFLINE: &[(&str, &str)] = &[
    ("original_size", "unused, as in the original"),
    ("predict", "unused, as in the original"),
    ("query", "the S-BKI node's evaluation switch; offline, run `mlmap eval points`"),
    ("visualize", "the S-BKI node's marker switch; offline, run `mlmap export`"),
    ("evaluation_result_prefix", "the S-BKI node's evaluation folder; offline, `mlmap eval points --json`"),
];

/// Why `key` does not change what an offline command computes, if it does not.
pub fn offline_note(key: &str) -> Option<&'static str> {
    if let Some((_, why)) = NOT_USED_OFFLINE.iter().find(|(k, _)| *k == key) {
        return Some(why);
    }
    KEYS.iter()
        .find(|(k, _, _)| *k == key)
        .filter(|(_, _, what)| what.contains("(ROS"))
        .map(|_| "read by the ROS nodes")
}

/// How deep `[`/`{` may nest in a configuration; the YAML parser takes
/// minutes over a few hundred kilobytes of brackets before it gives up.
const MAX_FLOW_DEPTH: usize = 64;

/// The deepest nesting of flow brackets in `text`, outside quoted strings and comments.
fn flow_depth(text: &str) -> usize {
    let (mut depth, mut deepest, mut quote, mut comment) = (0usize, 0usize, None::<char>, false);
    let mut previous = ' ';
    for c in text.chars() {
        match (quote, c) {
            _ if comment => comment = c != '\n',
            (Some(q), _) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '\'' | '"') => quote = Some(c),
            (None, '#') if previous.is_whitespace() => comment = true,
            (None, '[' | '{') => {
                depth += 1;
                deepest = deepest.max(depth);
            }
            (None, ']' | '}') => depth = depth.saturating_sub(1),
            _ => {}
        }
        previous = c;
    }
    deepest
}

#[derive(Clone, Debug)]
enum Origin {
    File(PathBuf),
    /// Embedded text (a built-in default), by name.
    Text(String),
    CommandLine,
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Origin::File(p) => write!(f, "{}", p.display()),
            Origin::Text(name) => write!(f, "{name}"),
            Origin::CommandLine => write!(f, "--set"),
        }
    }
}

impl RawConfig {
    /// Merges a YAML file into the configuration (its values win).
    pub fn load_file(&mut self, path: &Path) -> Result<()> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
            what: "config",
            path: path.to_path_buf(),
            source,
        })?;
        self.merge_yaml(&text, &path.display().to_string(), Origin::File(path.to_path_buf()))
    }

    /// Merges embedded YAML text (a built-in default); its relative paths are
    /// relative to the working directory.
    pub fn load_str(&mut self, text: &str, name: &str) -> Result<()> {
        self.merge_yaml(text, name, Origin::Text(name.to_string()))
    }

    fn merge_yaml(&mut self, text: &str, name: &str, origin: Origin) -> Result<()> {
        let depth = flow_depth(text);
        if depth > MAX_FLOW_DEPTH {
            fail!("config {name}: brackets nested {depth} deep (at most {MAX_FLOW_DEPTH})");
        }
        let doc: Value = serde_yaml_ng::from_str(text).map_err(|e| config_error!("config {name}: {e}"))?;
        let map = match doc {
            Value::Mapping(m) => m,
            Value::Null => Mapping::new(),
            _ => fail!("config {name}: expected a mapping of parameter names to values"),
        };
        for (k, v) in map {
            let key = k.as_str().ok_or_else(|| config_error!("config {name}: a key is not a string: {k:?}"))?;
            let ty = key_type(key).ok_or_else(|| config_error!("config {name}: unknown parameter `{key}`"))?;
            if !type_ok(ty, &v) {
                self.warnings.push(format!(
                    "config {name}: parameter `{key}` has a value of the wrong type ({}); using the default",
                    serde_yaml_ng::to_string(&v).unwrap_or_default().trim()
                ));
                self.values.remove(key);
                continue;
            }
            self.insert(key, v, origin.clone());
        }
        Ok(())
    }

    /// Sets `key`, noting which value it replaces (a later source wins).
    fn insert(&mut self, key: &str, v: Value, origin: Origin) {
        if let Some((old, old_origin)) = self.values.get(key) {
            if *old != v {
                let why = match origin {
                    Origin::CommandLine => "--set overrides the files",
                    _ => "a later file overrides an earlier one: the dataset file overrides the method file, as in the original",
                };
                self.overrides.push(format!(
                    "`{key}`: {} from {origin} overrides {} from {old_origin} ({why})",
                    show(&v),
                    show(old)
                ));
            }
        }
        self.values.insert(key.to_string(), (v, origin));
    }

    /// Applies a `key=value` override; the value is parsed as a YAML scalar.
    /// A dotted key (`synthetic.seed=11`, `synthetic.camera.width=128`) sets a
    /// field inside a structured parameter; the structure's own parser checks it.
    pub fn set(&mut self, assignment: &str) -> Result<()> {
        let (key, text) =
            assignment.split_once('=').ok_or_else(|| config_error!("--set {assignment}: expected KEY=VALUE"))?;
        let key = key.trim();
        let v: Value = serde_yaml_ng::from_str(text).map_err(|e| config_error!("--set {assignment}: {e}"))?;
        if let Some((top, path)) = key.split_once('.') {
            if key_type(top) != Some(Ty::Any) {
                fail!("--set {assignment}: `{top}` is not a structured parameter, so `{key}` is unknown");
            }
            let (mut root, origin) =
                self.values.remove(top).unwrap_or((Value::Mapping(Mapping::new()), Origin::CommandLine));
            let mut node = &mut root;
            for part in path.split('.') {
                if part.is_empty() {
                    fail!("--set {assignment}: empty field name in `{key}`");
                }
                if !node.is_mapping() {
                    *node = Value::Mapping(Mapping::new());
                }
                let m = node.as_mapping_mut().expect("a mapping");
                node = m.entry(Value::String(part.to_string())).or_insert(Value::Null);
            }
            *node = v;
            self.values.insert(top.to_string(), (root, origin));
            return Ok(());
        }
        let ty = key_type(key).ok_or_else(|| config_error!("--set {assignment}: unknown parameter `{key}`"))?;
        if !type_ok(ty, &v) {
            fail!("--set {assignment}: `{key}` expects a {ty:?} value");
        }
        self.insert(key, v, Origin::CommandLine);
        Ok(())
    }

    pub fn get(&self, key: &str) -> Option<&Value> {
        self.values.get(key).map(|(v, _)| v)
    }

    pub fn f64_or(&self, key: &str, default: f64) -> f64 {
        self.get(key).and_then(Value::as_f64).unwrap_or(default)
    }

    pub fn i64_or(&self, key: &str, default: i64) -> i64 {
        self.get(key).and_then(Value::as_i64).unwrap_or(default)
    }

    pub fn str_or<'a>(&'a self, key: &str, default: &'a str) -> &'a str {
        self.get(key).and_then(Value::as_str).unwrap_or(default)
    }

    pub fn has(&self, key: &str) -> bool {
        self.values.contains_key(key)
    }

    /// A path value: relative paths from a file are resolved against the file's folder.
    pub fn path(&self, key: &str) -> Option<PathBuf> {
        let (v, origin) = self.values.get(key)?;
        let p = PathBuf::from(v.as_str()?);
        Some(match origin {
            Origin::File(f) if p.is_relative() => f.parent().unwrap_or(Path::new(".")).join(p),
            _ => p,
        })
    }

    /// Deserialises a structured value (e.g. `layers`, `synthetic`).
    pub fn structured<T: for<'de> Deserialize<'de>>(&self, key: &str) -> Result<Option<T>> {
        match self.get(key) {
            None => Ok(None),
            Some(v) => {
                serde_yaml_ng::from_value(v.clone()).map(Some).map_err(|e| config_error!("parameter `{key}`: {e}"))
            }
        }
    }

    /// Each value, the source it came from and, for a key an offline command
    /// does not use, why (for summaries).
    pub fn provenance(&self) -> serde_json::Value {
        let m: serde_json::Map<String, serde_json::Value> = self
            .values
            .iter()
            .map(|(k, (v, origin))| {
                let mut e = serde_json::json!({ "value": serde_json::to_value(v).unwrap_or_default(), "from": origin.to_string() });
                if let Some(note) = offline_note(k) {
                    e["not_used_offline"] = note.into();
                }
                (k.clone(), e)
            })
            .collect();
        serde_json::Value::Object(m)
    }

    /// One line per value: key, value, source, and a note for keys an offline command does not use.
    pub fn describe(&self) -> Vec<String> {
        self.values
            .iter()
            .map(|(k, (v, origin))| {
                let note = offline_note(k).map(|n| format!("  (not used here: {n})")).unwrap_or_default();
                format!("{k:<22} {:<24} {origin}{note}", show(v))
            })
            .collect()
    }

    /// Every value as a flat JSON object (for summaries).
    pub fn to_json(&self) -> serde_json::Value {
        let m: serde_json::Map<String, serde_json::Value> = self
            .values
            .iter()
            .map(|(k, (v, _))| (k.clone(), serde_json::to_value(v).unwrap_or(serde_json::Value::Null)))
            .collect();
        serde_json::Value::Object(m)
    }
}

/// A value on one line, as JSON writes it (long ones shortened).
fn show(v: &Value) -> String {
    let text = serde_json::to_string(v).unwrap_or_default();
    match text.char_indices().nth(40) {
        Some((i, _)) => format!("{}…", &text[..i]),
        None => text,
    }
}

/// Loads `method` then `dataset` (dataset wins), then applies `sets`.
pub fn load(method: Option<&Path>, dataset: Option<&Path>, sets: &[String]) -> Result<RawConfig> {
    let mut c = RawConfig::default();
    if let Some(m) = method {
        c.load_file(m)?;
    }
    if let Some(d) = dataset {
        c.load_file(d)?;
    }
    for s in sets {
        c.set(s)?;
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn dataset_overrides_method_and_set_overrides_both() {
        let d = tempfile::tempdir().unwrap();
        let m = write(d.path(), "m.yaml", "resolution: 0.1\nsf2: 10.0\nell: 0.3\n");
        let s = write(d.path(), "d.yaml", "resolution: 0.3\ndir: data/seq\n");
        let c = load(Some(&m), Some(&s), &["ell=0.5".to_string()]).unwrap();
        assert_eq!(c.f64_or("resolution", 0.0), 0.3);
        assert_eq!(c.f64_or("sf2", 0.0), 10.0);
        assert_eq!(c.f64_or("ell", 0.0), 0.5);
        assert_eq!(c.path("dir").unwrap(), d.path().join("data/seq"));
        // Which value won, from where, and why.
        assert_eq!(c.overrides.len(), 2, "{:?}", c.overrides);
        let o = &c.overrides[0];
        assert!(
            o.contains("`resolution`: 0.3 from") && o.contains("d.yaml overrides 0.1 from") && o.contains("m.yaml"),
            "{o}"
        );
        assert!(o.contains("dataset file overrides the method file"), "{o}");
        assert!(c.overrides[1].starts_with("`ell`: 0.5 from --set overrides 0.3 from"), "{}", c.overrides[1]);
        assert_eq!(c.provenance()["ell"]["from"], "--set");
        assert!(c.provenance()["resolution"]["from"].as_str().unwrap().ends_with("d.yaml"));
        // The same value twice is no override.
        let again = load(Some(&m), Some(&m), &[]).unwrap();
        assert!(again.overrides.is_empty(), "{:?}", again.overrides);
    }

    #[test]
    fn keys_the_mapper_does_not_use_say_so() {
        let mut c = RawConfig::default();
        c.load_str(
            "resolution: 0.2
visualize: true
topic: /occupied_cells_vis_array
",
            "f.yaml",
        )
        .unwrap();
        let lines = c.describe();
        let line = |k: &str| lines.iter().find(|l| l.starts_with(k)).unwrap().clone();
        assert!(line("visualize").contains("not used here") && line("visualize").contains("mlmap export"), "{lines:?}");
        assert!(line("topic").contains("ROS nodes"), "{lines:?}");
        assert!(!line("resolution").contains("not used"), "{lines:?}");
        assert!(c.provenance()["topic"]["not_used_offline"].is_string());
    }

    #[test]
    fn deeply_nested_brackets_are_refused_quickly() {
        let deep = format!("layers: {}{}", "[".repeat(100_000), "]".repeat(100_000));
        // The depth in the message says it was refused before the parser ran.
        let e = RawConfig::default().load_str(&deep, "deep.yaml").unwrap_err().to_string();
        assert!(e.contains("deep.yaml") && e.contains("100000 deep"), "{e}");
        assert_eq!(flow_depth("a: '[[[' # {{{\nb: [1, {c: 2}]"), 2);
    }

    #[test]
    fn unknown_keys_are_errors_naming_key_and_file() {
        let d = tempfile::tempdir().unwrap();
        let m = write(d.path(), "m.yaml", "resolutoin: 0.1\n");
        let e = load(Some(&m), None, &[]).unwrap_err().to_string();
        assert!(e.contains("resolutoin") && e.contains("m.yaml"), "{e}");
        assert!(load(None, None, &["nope=1".into()]).unwrap_err().to_string().contains("nope"));
    }

    #[test]
    fn ill_typed_file_values_fall_back_with_a_warning_but_bad_sets_fail() {
        let d = tempfile::tempdir().unwrap();
        let m = write(d.path(), "m.yaml", "free_thresh: free_thresh\noccupied_thresh: 0.7\n");
        let c = load(Some(&m), None, &[]).unwrap();
        assert!(!c.has("free_thresh"));
        assert!(c.warnings[0].contains("free_thresh"));
        assert!(load(None, None, &["resolution=abc".into()]).is_err());
        assert!(load(None, None, &["resolution".into()]).is_err());
    }

    #[test]
    fn dotted_sets_reach_into_structured_parameters() {
        let mut c = RawConfig::default();
        c.load_str("synthetic:\n  seed: 7\n  scans: 20\n", "built in").unwrap();
        c.set("synthetic.seed=11").unwrap();
        c.set("synthetic.camera.width=64").unwrap();
        let s = c.get("synthetic").unwrap();
        assert_eq!(s["seed"].as_i64(), Some(11));
        assert_eq!(s["scans"].as_i64(), Some(20));
        assert_eq!(s["camera"]["width"].as_i64(), Some(64));
        assert!(c.set("resolution.x=1").unwrap_err().to_string().contains("not a structured"));
        assert!(c.set("nope.x=1").is_err());
    }

    #[test]
    fn integers_are_accepted_where_floats_are_expected() {
        let c = load(None, None, &["free_resolution=100".into()]).unwrap();
        assert_eq!(c.f64_or("free_resolution", 0.0), 100.0);
    }
}
