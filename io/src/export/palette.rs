//! Class colours from label-set files.

use anyhow::{bail, Result};
use mlmap_core::Layer;
use mlmap_datasets::LabelSet;

use mlmap::config::RawConfig;
use mlmap::dataset::label_set_named;

/// Colour of classes a palette does not list (as MultiLayerMapping draws them).
const OTHER: [u8; 3] = [255, 255, 255];

/// RGB colours per class id, from a label set.
#[derive(Clone, Debug, PartialEq)]
pub struct Palette {
    pub name: String,
    pub colors: Vec<[u8; 3]>,
    /// Class names where the label set gives them (for legends).
    pub names: Vec<String>,
}

impl Palette {
    pub fn from_label_set(set: &LabelSet) -> Self {
        Palette {
            name: set.name.clone(),
            colors: set.classes.iter().map(|c| c.color).collect(),
            names: set.classes.iter().map(|c| c.name.clone()).collect(),
        }
    }

    pub fn color(&self, class: u32) -> [u8; 3] {
        self.colors.get(class as usize).copied().unwrap_or(OTHER)
    }
}

/// The shipped label sets (built into the binary), by name.
fn shipped_label_sets() -> Vec<LabelSet> {
    let mut sets: Vec<LabelSet> = LabelSet::builtin_names().into_iter().filter_map(LabelSet::builtin).collect();
    sets.push(mlmap_sim::label_set());
    sets
}

/// The palette of a semantic layer: `--labels NAME` if given, else the label set
/// with the layer's class names, else the only shipped set with its class count.
pub fn resolve_palette(layer: &dyn Layer, labels: Option<&str>) -> Result<Palette> {
    let count = layer.channels() as u32;
    if let Some(name) = labels {
        let set = label_set_named(&RawConfig::default(), name)?;
        // Fewer colours than classes would draw the rest in one "other" colour, silently.
        if set.num_classes() < count {
            bail!(
                "--labels {name}: label set `{}` has {} classes, layer `{}` has {count}",
                set.name,
                set.num_classes(),
                layer.name()
            );
        }
        return Ok(Palette::from_label_set(&set));
    }
    let names = layer.class_names();
    let sets = shipped_label_sets();
    if !names.is_empty() {
        let by_names: Vec<&LabelSet> = sets
            .iter()
            .filter(|s| {
                s.num_classes() as usize == names.len()
                    && (0..s.num_classes()).all(|c| s.name(c) == Some(names[c as usize].as_str()))
            })
            .collect();
        if let Some(set) = by_names.first() {
            return Ok(Palette::from_label_set(set));
        }
    }
    let by_count: Vec<&LabelSet> = sets.iter().filter(|s| s.num_classes() == count).collect();
    match by_count.as_slice() {
        [one] => Ok(Palette::from_label_set(one)),
        [] => bail!(
            "no label set has {count} classes for layer `{}`; pass --labels NAME (a label file or config/labels/NAME.yaml)",
            layer.name()
        ),
        many => bail!(
            "layer `{}` has {count} classes and no class names matching a label set; pass --labels with one of: {}",
            layer.name(),
            many.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(", ")
        ),
    }
}
