//! A map's occupancy layer as `octomap_msgs/Octomap`, on the topics octomap_server
//! publishes (`octomap_binary`, `octomap_full`), so OctoMap's ROS tools (RViz's
//! octomap plugin, `octomap_saver`, ...) read mlmap's map as they read octomap_server's.
//!
//! The tree is the one `mlmap export --format bt` writes (`layer_occupancy_tree`), and
//! the data are encoded as octomap_msgs' `binaryMapToMsg` / `fullMapToMsg` do: the
//! bodies of the `.bt` and `.ot` files without their text headers.

use anyhow::{Context, Result};
use mlmap_core::Map;
use mlmap_io::export::{layer_occupancy_tree, pick_layer};
use octomap_bridge::{Occupancy, TreeKind};

use crate::msg::octomap_msgs::Octomap;
use crate::msg::std_msgs::Header;

/// octomap_server's topic of the binary (free/occupied) tree.
pub const BINARY_TOPIC: &str = "octomap_binary";
/// octomap_server's topic of the full tree (every node's log-odds).
pub const FULL_TOPIC: &str = "octomap_full";

/// The binary and the full `octomap_msgs/Octomap` message of the occupancy (or
/// semantic) layer named `layer`, in frame `frame` at `stamp`. Fails, naming the layer,
/// if the map has no such layer or the layer has no free/occupied state.
pub fn octomap_messages(map: &Map, layer: &str, frame: &str, stamp: rosrust::Time) -> Result<(Octomap, Octomap)> {
    let context = || format!("cannot encode layer `{layer}` as octomap_msgs/Octomap");
    let (found, grid) = pick_layer(map, Some(layer), &[]).with_context(context)?;
    let mut tree = layer_occupancy_tree(map, found, grid).with_context(context)?;
    let binary = tree.binary_data().with_context(context)?;
    let full = tree.full_data().with_context(context)?;
    let message = |binary: bool, data: Vec<u8>| Octomap {
        header: Header { seq: 0, stamp, frame_id: frame.to_owned() },
        binary,
        id: Occupancy::TYPE_NAME.to_owned(),
        resolution: tree.resolution(),
        // ROS int8[]: the same bytes, reinterpreted as octomap_msgs does.
        data: data.into_iter().map(|byte| byte as i8).collect(),
    };
    Ok((message(true, binary), message(false, full)))
}

#[cfg(test)]
mod tests {
    use std::path::{Path, PathBuf};

    use mlmap_io::export::{export, ExportOptions, Format};
    use octomap_bridge::{AnyTree, OcTree};

    use super::*;

    /// An occupancy layer and a traversability layer (no free/occupied state) over two
    /// frames of the synthetic world, coarse so that a debug build makes it quickly.
    const METHOD: &str = "
resolution: 0.2
block_depth: 3
sf2: 1.0
ell: 0.3
free_resolution: 1.0
ds_resolution: 0.2
max_range: 10
prior_A: 0.001
prior_B: 0.001
layers:
  - type: occupancy
  - type: traversability
    sources: [network]
";

    fn synthetic_map() -> Map {
        let dataset = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/datasets/synthetic.yaml");
        let mut cfg = mlmap::config::RawConfig::default();
        cfg.load_str(METHOD, "test method").unwrap();
        cfg.load_file(&dataset).unwrap();
        cfg.set("scan_num=2").unwrap();
        let mut map = mlmap::setup::new_map(&cfg).unwrap();
        let scans = mlmap::dataset::open(&cfg).unwrap();
        for i in 0..scans.len() {
            map.insert(&scans.scan(i).unwrap()).unwrap();
        }
        map
    }

    /// Writes the layer as `mlmap export --format <format>` does.
    fn exported(map: &Map, format: Format, dir: &Path, name: &str) -> PathBuf {
        let path = dir.join(name);
        let options = ExportOptions { layer: Some("occupancy".into()), ..ExportOptions::default() };
        export(map, format, &options, &path).unwrap();
        path
    }

    /// A file's bytes after its `data` line: what the message must carry.
    fn file_body(path: &Path) -> Vec<u8> {
        let bytes = std::fs::read(path).unwrap();
        let start = bytes.windows(6).position(|w| w == b"\ndata\n").expect("a data line") + 6;
        bytes[start..].to_vec()
    }

    fn bytes(message: &Octomap) -> Vec<u8> {
        message.data.iter().map(|&byte| byte as u8).collect()
    }

    #[test]
    fn messages_decode_to_the_trees_mlmap_export_writes() {
        let map = synthetic_map();
        let stamp = rosrust::Time { sec: 12, nsec: 34 };
        let (binary, full) = octomap_messages(&map, "occupancy", "map", stamp).unwrap();
        for (message, is_binary) in [(&binary, true), (&full, false)] {
            assert_eq!(message.binary, is_binary);
            assert_eq!(message.id, "OcTree");
            assert_eq!(message.resolution, 0.2);
            assert_eq!((message.header.frame_id.as_str(), message.header.stamp), ("map", stamp));
        }
        let dir = tempfile::tempdir().unwrap();

        let bt = exported(&map, Format::Bt, dir.path(), "map.bt");
        assert_eq!(bytes(&binary), file_body(&bt), "binary data is the .bt body");
        let from_message = OcTree::from_binary_data(&bytes(&binary), binary.resolution).unwrap();
        let from_file = OcTree::read_bt(&bt).unwrap();
        assert_eq!(from_message.resolution(), from_file.resolution());
        assert_eq!(from_message.num_leaves(), from_file.num_leaves());
        let leaves = from_message.leaves().unwrap();
        assert_eq!(leaves, from_file.leaves().unwrap());
        let occupied = leaves.iter().filter(|leaf| leaf.occupancy() > 0.5).count();
        assert!(occupied > 100 && leaves.len() - occupied > 100, "{occupied} of {} leaves occupied", leaves.len());

        let ot = exported(&map, Format::Ot, dir.path(), "map.ot");
        assert_eq!(bytes(&full), file_body(&ot), "full data is the .ot body");
        let from_message = OcTree::from_full_data(&bytes(&full), full.resolution).unwrap();
        let AnyTree::OcTree(from_file) = AnyTree::read_ot(&ot).unwrap() else { panic!("exported an OcTree") };
        assert_eq!(from_message.resolution(), from_file.resolution());
        let full_leaves = from_message.leaves().unwrap();
        assert_eq!(full_leaves, from_file.leaves().unwrap(), "every log-odds as exported");
        // Both messages hold the same leaves; the binary one only their state.
        assert_eq!(full_leaves.len(), leaves.len());
        for (exact, state) in full_leaves.iter().zip(&leaves) {
            assert_eq!((exact.x, exact.y, exact.z, exact.depth), (state.x, state.y, state.z, state.depth));
            assert_eq!(exact.occupancy() > 0.5, state.occupancy() > 0.5, "{exact:?}");
        }
    }

    #[test]
    fn layers_without_occupancy_are_refused_by_name() {
        let map = synthetic_map();
        let error = octomap_messages(&map, "traversability", "map", rosrust::Time::default()).unwrap_err();
        let text = format!("{error:#}");
        assert!(text.contains("layer `traversability`") && text.contains("no free/occupied state"), "{text}");
        let error = octomap_messages(&map, "elevation", "map", rosrust::Time::default()).unwrap_err();
        let text = format!("{error:#}");
        assert!(text.contains("`elevation`") && text.contains("occupancy, traversability"), "{text}");
    }
}
