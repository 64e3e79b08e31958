//! A label set: the classes a dataset's labels mean, their names and colours,
//! how raw dataset ids map to them, and which of them a robot can drive on.
//! Label sets are data files (`config/labels/*.yaml`), not code.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{read_text, DatasetError};

/// The shipped SemanticKITTI label set (20 train ids).
const SEMANTICKITTI_YAML: &str = include_str!("../../config/labels/semantickitti.yaml");

/// The label sets shipped in `config/labels/`, built into the binary: (name, YAML).
const BUILTIN: [(&str, &str); 4] = [
    ("semantickitti", SEMANTICKITTI_YAML),
    ("cityscapes", include_str!("../../config/labels/cityscapes.yaml")),
    ("nclt", include_str!("../../config/labels/nclt.yaml")),
    ("tartanair", include_str!("../../config/labels/tartanair.yaml")),
];

/// One class: its id (0..num_classes, in order), name and RGB display colour.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabelClass {
    pub id: u32,
    pub name: String,
    pub color: [u8; 3],
}

/// Classes and their mapping, as parsed from a label YAML file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabelSet {
    pub name: String,
    /// Listed in id order: `classes[i].id == i`.
    pub classes: Vec<LabelClass>,
    /// Raw dataset id → class id; ids not listed map to 0. Without a map, raw ids are class ids.
    #[serde(default)]
    pub learning_map: Option<BTreeMap<u32, u32>>,
    #[serde(default)]
    pub traversable: Vec<u32>,
    #[serde(default)]
    pub untraversable: Vec<u32>,
    /// Other readings of the ground truth for evaluation, by name: raw ids
    /// whose class differs from `learning_map` (`mlmap eval points --label-set NAME`).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub evaluation_maps: BTreeMap<String, BTreeMap<u32, u32>>,
}

impl LabelSet {
    /// The SemanticKITTI label set shipped in `config/labels/semantickitti.yaml`.
    pub fn semantickitti() -> LabelSet {
        LabelSet::from_yaml(Path::new("config/labels/semantickitti.yaml (built in)"), SEMANTICKITTI_YAML)
            .expect("the built-in SemanticKITTI label file is valid (checked by a unit test)")
    }

    /// A label set shipped in `config/labels/` by name (`semantickitti`,
    /// `cityscapes`, `nclt`, `tartanair`).
    pub fn builtin(name: &str) -> Option<LabelSet> {
        BUILTIN.iter().find(|(n, _)| *n == name).map(|(n, text)| {
            LabelSet::from_yaml(Path::new(&format!("config/labels/{n}.yaml (built in)")), text)
                .expect("built-in label files are valid (checked by a unit test)")
        })
    }

    /// This set with the evaluation map `name` applied to its learning map
    /// (`default`: the learning map itself).
    pub fn for_evaluation(&self, name: &str) -> Result<LabelSet, String> {
        if name == "default" {
            return Ok(self.clone());
        }
        let overrides = self.evaluation_maps.get(name).ok_or_else(|| {
            let known: Vec<&str> =
                std::iter::once("default").chain(self.evaluation_maps.keys().map(String::as_str)).collect();
            format!("label set `{}` has no evaluation map `{name}` (it has: {})", self.name, known.join(", "))
        })?;
        let mut set = self.clone();
        let mut map = set.learning_map.take().unwrap_or_else(|| (0..self.num_classes()).map(|c| (c, c)).collect());
        map.extend(overrides);
        set.learning_map = Some(map);
        Ok(set)
    }

    /// Names of the built-in label sets.
    pub fn builtin_names() -> Vec<&'static str> {
        BUILTIN.iter().map(|(n, _)| *n).collect()
    }

    /// Reads and checks a label YAML file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<LabelSet, DatasetError> {
        let path = path.as_ref();
        LabelSet::from_yaml(path, &read_text(path)?)
    }

    /// Parses and checks label YAML text; `path` names it in errors.
    pub fn from_yaml(path: &Path, text: &str) -> Result<LabelSet, DatasetError> {
        let set: LabelSet = serde_yaml_ng::from_str(text).map_err(|e| match e.location() {
            Some(at) => DatasetError::syntax(path, at.line(), e.to_string()),
            None => DatasetError::invalid(path, e.to_string()),
        })?;
        set.validate().map_err(|message| DatasetError::Invalid { path: PathBuf::from(path), message })?;
        Ok(set)
    }

    fn validate(&self) -> Result<(), String> {
        for (index, class) in self.classes.iter().enumerate() {
            if class.id as usize != index {
                return Err(format!(
                    "class `{}` has id {}, expected {index} (ids must be 0, 1, 2, ...)",
                    class.name, class.id
                ));
            }
        }
        let n = self.num_classes();
        let known = |what: &str, id: u32| {
            if id < n {
                Ok(())
            } else {
                Err(format!("{what} names class {id}, but there are {n} classes"))
            }
        };
        for (&raw, &id) in self.learning_map.iter().flatten() {
            known(&format!("learning_map entry {raw}"), id)?;
        }
        for (name, map) in &self.evaluation_maps {
            for (&raw, &id) in map {
                known(&format!("evaluation map `{name}` entry {raw}"), id)?;
            }
        }
        for &id in &self.traversable {
            known("traversable", id)?;
        }
        for &id in &self.untraversable {
            known("untraversable", id)?;
            if self.traversable.contains(&id) {
                return Err(format!("class {id} is both traversable and untraversable"));
            }
        }
        Ok(())
    }

    /// The class id of a raw dataset id (0 for ids the learning map does not list).
    pub fn map_raw(&self, raw: u32) -> u32 {
        match &self.learning_map {
            Some(map) => map.get(&raw).copied().unwrap_or(0),
            None => raw,
        }
    }

    pub fn num_classes(&self) -> u32 {
        self.classes.len() as u32
    }

    /// RGB display colour of class `id`.
    pub fn color(&self, id: u32) -> Option<[u8; 3]> {
        self.classes.get(id as usize).map(|c| c.color)
    }

    pub fn name(&self, id: u32) -> Option<&str> {
        self.classes.get(id as usize).map(|c| c.name.as_str())
    }

    pub fn is_traversable(&self, id: u32) -> bool {
        self.traversable.contains(&id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_label_set_parses() {
        for n in LabelSet::builtin_names() {
            let set = LabelSet::builtin(n).unwrap();
            assert!(set.num_classes() >= 2, "{n}");
        }
        assert!(LabelSet::builtin("nope").is_none());
    }

    #[test]
    fn built_in_semantickitti_set_is_valid_and_follows_the_benchmark_map() {
        let set = LabelSet::semantickitti();
        assert_eq!(set.name, "semantickitti");
        assert_eq!(set.num_classes(), 20);
        let table = [
            (0, 0),
            (1, 0),
            (10, 1),
            (11, 2),
            (13, 5),
            (15, 3),
            (16, 5),
            (18, 4),
            (20, 5),
            (30, 6),
            (31, 7),
            (32, 8),
            (40, 9),
            (44, 10),
            (48, 11),
            (49, 12),
            (50, 13),
            (51, 14),
            (52, 0),
            (60, 9),
            (70, 15),
            (71, 16),
            (72, 17),
            (80, 18),
            (81, 19),
            (99, 0),
            (252, 1),
            (253, 7),
            (254, 6),
            (255, 8),
            (256, 5),
            (257, 5),
            (258, 4),
            (259, 5),
            (7, 0),
            (1000, 0),
        ];
        for (raw, train) in table {
            assert_eq!(set.map_raw(raw), train, "raw {raw}");
        }
        assert_eq!(set.name(9), Some("road"));
        assert_eq!(set.color(1), Some([100, 150, 245]));
        assert_eq!(set.name(20), None);
        assert_eq!(set.traversable, vec![9, 10, 11, 12, 17]);
        let mut all: Vec<u32> = set.traversable.iter().chain(&set.untraversable).copied().collect();
        all.sort_unstable();
        assert_eq!(all, (1..20).collect::<Vec<u32>>());
    }

    #[test]
    fn without_learning_map_raw_ids_are_class_ids() {
        let yaml =
            "name: toy\nclasses:\n  - {id: 0, name: free, color: [0, 0, 0]}\n  - {id: 1, name: a, color: [1, 2, 3]}\n";
        let set = LabelSet::from_yaml(Path::new("toy.yaml"), yaml).expect("valid");
        assert_eq!(set.map_raw(1), 1);
        assert!(set.traversable.is_empty());
    }

    #[test]
    fn bad_label_files_are_errors_naming_the_file() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("labels.yaml");
        let cases = [
            "name: x\nclasses:\n  - {id: 1, name: a, color: [0, 0, 0]}\n",
            "name: x\nclasses: []\nlearning_map: {5: 3}\n",
            "name: x\nclasses:\n  - {id: 0, name: a, color: [0, 0, 0]}\ntraversable: [0]\nuntraversable: [0]\n",
            "name: x\nclases: []\n",
            "name: x\nclasses:\n  - {id: 0, name: a, color: [0, 0, 300]}\n",
            "",
        ];
        for yaml in cases {
            std::fs::write(&path, yaml).expect("write fixture");
            let err = LabelSet::from_file(&path).expect_err(yaml);
            crate::test_data::assert_names_file(&err, &path);
        }
    }
}
