//! Loading `.bt` and `.ot` files. The whole file is read and checked in Rust (header,
//! then the node structure), and only a body known to be well formed is handed to
//! liboctomap's `readBinaryData` / `readData`.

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

    /// Fails unless the body holds exactly the number of nodes the header announces.
    fn check_node_count(&self, counted: Result<usize, String>) -> Result<(), Error> {
        if self.header.size == 0 {
            // liboctomap reads no body at all for an empty tree.
            return Ok(());
        }
        let counted = counted.map_err(|reason| self.corrupt(reason))?;
        if counted != self.header.size {
            return Err(self.corrupt(format!(
                "the header announces {} nodes but the tree data holds {counted}",
                self.header.size
            )));
        }
        Ok(())
    }

    fn read_binary(&self) -> Result<OcTree, Error> {
        if self.header.tree_type != Occupancy::TYPE_NAME {
            return Err(self.unsupported("OcTree (the only type read from .bt files)"));
        }
        self.check_node_count(count_binary_nodes(self.body()))?;
        let native = ffi::deserialize_binary(self.body(), self.header.resolution, self.header.size)
            .map_err(|exception| self.corrupt(format!("liboctomap: {}", exception.what())))?;
        Ok(Tree::from_native(native))
    }

    fn read_full(&self) -> Result<AnyTree, Error> {
        let colored = match self.header.tree_type.as_str() {
            "OcTree" => false,
            "ColorOcTree" => true,
            _ => return Err(self.unsupported("OcTree or ColorOcTree")),
        };
        let value_bytes = if colored { COLOR_OCTREE_VALUE_BYTES } else { OCTREE_VALUE_BYTES };
        self.check_node_count(count_full_nodes(self.body(), value_bytes))?;
        let native = ffi::deserialize_full(self.body(), self.header.resolution, colored, self.header.size)
            .map_err(|exception| self.corrupt(format!("liboctomap: {}", exception.what())))?;
        Ok(if colored {
            AnyTree::ColorOcTree(Tree::from_native(native))
        } else {
            AnyTree::OcTree(Tree::from_native(native))
        })
    }
}
