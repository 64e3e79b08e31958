//! The two liboctomap tree types this crate binds, as type-level markers, so that one
//! generic [`Tree`](crate::Tree) serves both and colour methods exist only on colour trees.

mod sealed {
    pub trait Sealed {}
}

/// What a [`Tree`](crate::Tree) stores per node. Sealed: only the two kinds below exist.
pub trait TreeKind: sealed::Sealed {
    /// Whether nodes carry an RGB colour (`octomap::ColorOcTree`).
    const COLORED: bool;
    /// The tree type's name in liboctomap and in `.ot` / `.bt` headers.
    const TYPE_NAME: &'static str;
}

/// Marker for `octomap::OcTree`: occupancy only. See [`OcTree`](crate::OcTree).
#[derive(Debug)]
pub enum Occupancy {}

/// Marker for `octomap::ColorOcTree`: occupancy and an RGB colour. See
/// [`ColorOcTree`](crate::ColorOcTree).
#[derive(Debug)]
pub enum Colored {}

impl sealed::Sealed for Occupancy {}
impl sealed::Sealed for Colored {}

impl TreeKind for Occupancy {
    const COLORED: bool = false;
    const TYPE_NAME: &'static str = "OcTree";
}

impl TreeKind for Colored {
    const COLORED: bool = true;
    const TYPE_NAME: &'static str = "ColorOcTree";
}
