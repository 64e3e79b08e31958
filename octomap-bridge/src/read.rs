//! Loading `.bt` and `.ot` files, or their bodies from memory (an `octomap_msgs/Octomap`
//! message's `data`). The whole file is read and checked in Rust (header, then the node
//! structure), and only a body known to be well formed is handed to liboctomap's
//! `readBinaryData` / `readData`.

use std::fs;
use std::path::{Path, PathBuf};

use crate::error::Error;
use crate::ffi;
use crate::file_body::{count_binary_nodes, count_full_nodes, COLOR_OCTREE_VALUE_BYTES, OCTREE_VALUE_BYTES};
use crate::file_header::{parse_header, Encoding, FileHeader};
use crate::kind::{Colored, Occupancy, TreeKind};
use crate::tree::{ColorOcTree, OcTree, Tree};

/// A tree read from a file whose type is only known once its header is read.
#[derive(Debug)]
pub enum AnyTree {
    OcTree(OcTree),
    ColorOcTree(ColorOcTree),
}

impl OcTree {
    /// Reads a `.bt` file (liboctomap's `readBinary`). Such a file stores only whether
    /// each leaf is free or occupied; the leaves come back with liboctomap's default
    /// clamping thresholds as log-odds (-2.0 free, 3.5 occupied), inner nodes with the
    /// maximum of their children.
    pub fn read_bt(path: impl AsRef<Path>) -> Result<OcTree, Error> {
        let file = OctomapFile::load(path.as_ref())?;
        match file.header.encoding {
            Encoding::Binary => file.read_binary(),
            Encoding::Full => Err(file.corrupt("it is an .ot file; read it with AnyTree::read_ot")),
        }
    }
}

impl OcTree {
    /// Reads a tree from the body of a `.bt` file without its text header, as
    /// octomap_msgs' `binaryMsgToMap` does with a binary message's `data` (liboctomap's
    /// `readBinaryData`). Leaves come back as in [`read_bt`](OcTree::read_bt).
    pub fn from_binary_data(data: &[u8], resolution: f64) -> Result<OcTree, Error> {
        check_resolution(resolution)?;
        decode_binary(data, resolution, None).map_err(|reason| Error::CorruptData { encoding: "binary", reason })
    }
}

impl<K: TreeKind> Tree<K> {
    /// Reads a tree of kind `K` from the body of an `.ot` file without its text header, as
    /// octomap_msgs' `fullMsgToMap` does with a full message's `data` (liboctomap's
    /// `readData`); the message's `id` says which kind it is.
    pub fn from_full_data(data: &[u8], resolution: f64) -> Result<Self, Error> {
        check_resolution(resolution)?;
        decode_full::<K>(data, resolution, None).map_err(|reason| Error::CorruptData { encoding: "full", reason })
    }
}

impl AnyTree {
    /// Reads an `.ot` file (liboctomap's `AbstractOcTree::read`): an `OcTree` or a
    /// `ColorOcTree`, every node's log-odds (and colour) exactly as written.
    pub fn read_ot(path: impl AsRef<Path>) -> Result<AnyTree, Error> {
        let file = OctomapFile::load(path.as_ref())?;
        match file.header.encoding {
            Encoding::Full => file.read_full(),
            Encoding::Binary => Err(file.corrupt("it is a .bt file; read it with OcTree::read_bt")),
        }
    }

    /// Reads either format, recognised by the file's first line rather than its name.
    pub fn read(path: impl AsRef<Path>) -> Result<AnyTree, Error> {
        let file = OctomapFile::load(path.as_ref())?;
        match file.header.encoding {
            Encoding::Binary => file.read_binary().map(AnyTree::OcTree),
            Encoding::Full => file.read_full(),
        }
    }

    /// liboctomap's name of the tree type: `OcTree` or `ColorOcTree`.
    pub fn type_name(&self) -> &'static str {
        match self {
            AnyTree::OcTree(_) => Occupancy::TYPE_NAME,
            AnyTree::ColorOcTree(_) => Colored::TYPE_NAME,
        }
    }
}

/// A file's bytes with its parsed header.
struct OctomapFile {
    path: PathBuf,
    bytes: Vec<u8>,
    header: FileHeader,
}

impl OctomapFile {
    fn load(path: &Path) -> Result<Self, Error> {
        let bytes = fs::read(path).map_err(|source| Error::Read { path: path.to_owned(), source })?;
        let header = parse_header(&bytes).map_err(|reason| Error::Corrupt { path: path.to_owned(), reason })?;
        Ok(OctomapFile { path: path.to_owned(), bytes, header })
    }

    fn body(&self) -> &[u8] {
        &self.bytes[self.header.body_start..]
    }

    fn corrupt(&self, reason: impl Into<String>) -> Error {
        Error::Corrupt { path: self.path.clone(), reason: reason.into() }
    }

    fn unsupported(&self, expected: &'static str) -> Error {
        Error::UnsupportedTreeType { path: self.path.clone(), tree_type: self.header.tree_type.clone(), expected }
    }

    fn read_binary(&self) -> Result<OcTree, Error> {
        if self.header.tree_type != Occupancy::TYPE_NAME {
            return Err(self.unsupported("OcTree (the only type read from .bt files)"));
        }
        decode_binary(self.body(), self.header.resolution, Some(self.header.size))
            .map_err(|reason| self.corrupt(reason))
    }

    fn read_full(&self) -> Result<AnyTree, Error> {
        let (resolution, size) = (self.header.resolution, Some(self.header.size));
        let tree = match self.header.tree_type.as_str() {
            "OcTree" => decode_full::<Occupancy>(self.body(), resolution, size).map(AnyTree::OcTree),
            "ColorOcTree" => decode_full::<Colored>(self.body(), resolution, size).map(AnyTree::ColorOcTree),
            _ => return Err(self.unsupported("OcTree or ColorOcTree")),
        };
        tree.map_err(|reason| self.corrupt(reason))
    }
}

fn check_resolution(resolution: f64) -> Result<(), Error> {
    if resolution.is_finite() && resolution > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidResolution(resolution))
    }
}

/// The number of nodes a body must hold: what the file header announces, or for data
/// without a header what the body itself holds.
fn node_count(
    counted: impl FnOnce() -> Result<usize, String>,
    body: &[u8],
    announced: Option<usize>,
) -> Result<usize, String> {
    match announced {
        // liboctomap reads no body at all for an empty tree.
        Some(0) => Ok(0),
        // ...and writes none: octomap_msgs sends an empty tree as empty data.
        None if body.is_empty() => Ok(0),
        None => counted(),
        Some(announced) => {
            let counted = counted()?;
            if counted != announced {
                return Err(format!("the header announces {announced} nodes but the tree data holds {counted}"));
            }
            Ok(announced)
        }
    }
}

/// Checks a `.bt` body and has liboctomap read it.
fn decode_binary(body: &[u8], resolution: f64, announced: Option<usize>) -> Result<OcTree, String> {
    let nodes = node_count(|| count_binary_nodes(body), body, announced)?;
    let native = ffi::deserialize_binary(body, resolution, nodes)
        .map_err(|exception| format!("liboctomap: {}", exception.what()))?;
    Ok(Tree::from_native(native))
}

/// Checks an `.ot` body of a `K` tree and has liboctomap read it.
fn decode_full<K: TreeKind>(body: &[u8], resolution: f64, announced: Option<usize>) -> Result<Tree<K>, String> {
    let value_bytes = if K::COLORED { COLOR_OCTREE_VALUE_BYTES } else { OCTREE_VALUE_BYTES };
    let nodes = node_count(|| count_full_nodes(body, value_bytes), body, announced)?;
    let native = ffi::deserialize_full(body, resolution, K::COLORED, nodes)
        .map_err(|exception| format!("liboctomap: {}", exception.what()))?;
    Ok(Tree::from_native(native))
}
