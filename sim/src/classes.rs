//! The classes of the synthetic world, their materials and the per-surface truth.
//!
//! The table here and `config/labels/synthetic.yaml` describe the same label set
//! (a unit test keeps them equal).

use std::fmt::Write as _;

use mlmap_datasets::labels::{LabelClass, LabelSet};
use mlmap_datasets::SurfaceSample;

/// Class ids of the synthetic label set. Class 0 is free space / no surface.
pub mod class {
    pub const UNLABELED: u32 = 0;
    pub const ROAD: u32 = 1;
    pub const SIDEWALK: u32 = 2;
    pub const CURB: u32 = 3;
    pub const TERRAIN: u32 = 4;
    pub const GRAVEL: u32 = 5;
    pub const MUD: u32 = 6;
    pub const BUILDING: u32 = 7;
    pub const WALL: u32 = 8;
    pub const CAR: u32 = 9;
    pub const POLE: u32 = 10;
    pub const TRUNK: u32 = 11;
    pub const VEGETATION: u32 = 12;
    pub const STAIRS: u32 = 13;
}

/// One class of the synthetic world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClassInfo {
    pub id: u32,
    pub name: &'static str,
    /// Display colour of label images (RGB), not the rendered material colour.
    pub color: [u8; 3],
    /// `Some(true)`: semantically traversable, `Some(false)`: untraversable,
    /// `None`: neither (class 0).
    pub traversable: Option<bool>,
    /// Mean friction coefficient of the material; `None` for surfaces a robot
    /// never stands on (facades, vehicles, poles, foliage), measured as NaN.
    pub friction: Option<f32>,
}

const fn info(
    id: u32,
    name: &'static str,
    color: [u8; 3],
    traversable: Option<bool>,
    friction: Option<f32>,
) -> ClassInfo {
    ClassInfo { id, name, color, traversable, friction }
}

/// All classes, indexed by id.
///
/// Mud is semantically untraversable (a wheeled or legged robot sinks or slips:
/// friction 0.2) while gravel is traversable; curbs are untraversable because
/// they are steps. The exact traversability truth additionally uses geometry,
/// see [`SurfaceTruth`].
pub const CLASSES: [ClassInfo; 14] = [
    info(class::UNLABELED, "unlabeled", [0, 0, 0], None, None),
    info(class::ROAD, "road", [255, 0, 255], Some(true), Some(0.80)),
    info(class::SIDEWALK, "sidewalk", [75, 0, 75], Some(true), Some(0.70)),
    info(class::CURB, "curb", [255, 150, 255], Some(false), Some(0.70)),
    info(class::TERRAIN, "terrain", [150, 240, 80], Some(true), Some(0.45)),
    info(class::GRAVEL, "gravel", [175, 0, 75], Some(true), Some(0.55)),
    info(class::MUD, "mud", [110, 70, 30], Some(false), Some(0.20)),
    info(class::BUILDING, "building", [255, 200, 0], Some(false), None),
    info(class::WALL, "wall", [255, 120, 50], Some(false), None),
    info(class::CAR, "car", [100, 150, 245], Some(false), None),
    info(class::POLE, "pole", [255, 240, 150], Some(false), None),
    info(class::TRUNK, "trunk", [135, 60, 0], Some(false), None),
    info(class::VEGETATION, "vegetation", [0, 175, 0], Some(false), None),
    info(class::STAIRS, "stairs", [255, 90, 180], Some(true), Some(0.65)),
];

/// Number of classes including class 0.
pub const NUM_CLASSES: u32 = CLASSES.len() as u32;

/// The semantic traversability of a class (false for class 0 and unknown ids).
pub fn class_is_traversable(id: u32) -> bool {
    CLASSES.get(id as usize).and_then(|c| c.traversable).unwrap_or(false)
}

/// The classes the simulated network confuses a class with, with relative weights.
pub(crate) fn confusable_with(id: u32) -> &'static [(u32, f64)] {
    use class::*;
    match id {
        ROAD => &[(SIDEWALK, 0.6), (CURB, 0.15), (GRAVEL, 0.15), (TERRAIN, 0.1)],
        SIDEWALK => &[(ROAD, 0.55), (CURB, 0.2), (STAIRS, 0.15), (BUILDING, 0.1)],
        CURB => &[(SIDEWALK, 0.5), (ROAD, 0.4), (WALL, 0.1)],
        TERRAIN => &[(VEGETATION, 0.45), (GRAVEL, 0.25), (MUD, 0.2), (SIDEWALK, 0.1)],
        GRAVEL => &[(TERRAIN, 0.5), (ROAD, 0.25), (SIDEWALK, 0.15), (MUD, 0.1)],
        MUD => &[(TERRAIN, 0.6), (GRAVEL, 0.3), (ROAD, 0.1)],
        BUILDING => &[(WALL, 0.6), (VEGETATION, 0.15), (CAR, 0.1), (POLE, 0.15)],
        WALL => &[(BUILDING, 0.6), (VEGETATION, 0.2), (SIDEWALK, 0.2)],
        CAR => &[(BUILDING, 0.4), (WALL, 0.3), (ROAD, 0.3)],
        POLE => &[(TRUNK, 0.5), (BUILDING, 0.3), (VEGETATION, 0.2)],
        TRUNK => &[(POLE, 0.4), (VEGETATION, 0.5), (BUILDING, 0.1)],
        VEGETATION => &[(TERRAIN, 0.5), (TRUNK, 0.25), (BUILDING, 0.25)],
        STAIRS => &[(SIDEWALK, 0.7), (CURB, 0.2), (BUILDING, 0.1)],
        _ => &[(TERRAIN, 1.0)],
    }
}

/// How hard a class is for the simulated network, added to its error score:
/// large surfaces are easy, thin or rare ones hard.
pub(crate) fn difficulty(id: u32) -> f64 {
    use class::*;
    match id {
        ROAD | BUILDING => -0.4,
        TERRAIN | SIDEWALK => -0.1,
        VEGETATION | CAR | WALL => 0.0,
        GRAVEL | STAIRS => 0.3,
        MUD | CURB | POLE | TRUNK => 0.5,
        _ => 0.0,
    }
}

/// The exact ground truth of one surface point.
///
/// `traversable` is true iff all of:
/// - the class is semantically traversable ([`CLASSES`]: road, sidewalk,
///   terrain, gravel, stairs);
/// - the point is on a walkable face: the terrain or the top of a raised
///   pavement, curb or stair tread (never a vertical face);
/// - the terrain slope there, the angle of the terrain gradient taken by central
///   differences over ±0.1 m, is at most `robot.max_slope_rad` (raised slabs are
///   flat);
/// - no step higher than `robot.max_step_m` lies within `robot.step_window_m`
///   (horizontally) of the point, a step being the height jump of the walkable
///   ground across the edge of a curb, sidewalk, stair tread or porch.
///
/// Roughness is not modelled: the terrain has no relief below decimetres.
/// `friction` is the material's friction coefficient, varying smoothly by
/// ±0.03 over a few metres, or NaN where the class has none ([`ClassInfo::friction`]).
/// Equality compares `friction` bitwise, so NaN equals NaN.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceTruth {
    pub class: u32,
    pub traversable: bool,
    pub friction: f32,
}

impl PartialEq for SurfaceTruth {
    fn eq(&self, other: &Self) -> bool {
        self.class == other.class
            && self.traversable == other.traversable
            && self.friction.to_bits() == other.friction.to_bits()
    }
}

impl Eq for SurfaceTruth {}

impl SurfaceTruth {
    /// The truth at `point` as the evaluation protocols take it (friction as the field).
    pub fn sample_at(&self, point: [f32; 3]) -> SurfaceSample {
        SurfaceSample { point, traversable: self.traversable, field: self.friction }
    }
}

/// The label set as a [`LabelSet`], the same as `config/labels/synthetic.yaml`.
pub fn label_set() -> LabelSet {
    let classes = CLASSES.iter().map(|c| LabelClass { id: c.id, name: c.name.to_string(), color: c.color }).collect();
    let with =
        |want: bool| -> Vec<u32> { CLASSES.iter().filter(|c| c.traversable == Some(want)).map(|c| c.id).collect() };
    LabelSet {
        name: "synthetic".to_string(),
        classes,
        learning_map: None,
        traversable: with(true),
        untraversable: with(false),
        evaluation_maps: Default::default(),
    }
}

/// The label set in the YAML layout of `config/labels/*.yaml`.
pub fn label_set_yaml() -> String {
    let set = label_set();
    let mut out = String::from("name: synthetic\n\nclasses:\n");
    for c in &set.classes {
        let _ = writeln!(
            out,
            "  - {{ id: {}, name: {}, color: [{}, {}, {}] }}",
            c.id, c.name, c.color[0], c.color[1], c.color[2]
        );
    }
    let list = |ids: &[u32]| ids.iter().map(u32::to_string).collect::<Vec<_>>().join(", ");
    let _ = write!(out, "\ntraversable: [{}]\nuntraversable: [{}]\n", list(&set.traversable), list(&set.untraversable));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_ids_are_indices_and_confusions_name_other_real_classes() {
        for (i, c) in CLASSES.iter().enumerate() {
            assert_eq!(c.id as usize, i);
            if c.id != class::UNLABELED {
                let targets = confusable_with(c.id);
                assert!(!targets.is_empty());
                for &(t, w) in targets {
                    assert!(t != c.id && t != class::UNLABELED && t < NUM_CLASSES && w > 0.0, "{}", c.name);
                }
            }
        }
    }

    #[test]
    fn shipped_label_file_matches_the_table() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../config/labels/synthetic.yaml");
        let text = std::fs::read_to_string(path).expect("config/labels/synthetic.yaml exists");
        let from_file = LabelSet::from_yaml(std::path::Path::new(path), &text).expect("valid label file");
        assert_eq!(from_file, label_set());
        let generated =
            LabelSet::from_yaml(std::path::Path::new("generated"), &label_set_yaml()).expect("generated YAML parses");
        assert_eq!(generated, label_set());
        assert!(!from_file.traversable.contains(&0) && !from_file.untraversable.contains(&0));
    }
}
