//! Seeded mutation tests of what mlmap reads itself (see
//! `mlmap_core::testing::fuzz`): `.mlmap` map files and configuration YAML.
//! Each must be read or refused with a message, never panic, hang or abort;
//! a configuration asking for an absurd map must be refused before anything
//! is allocated. `scripts/fuzz.sh` runs more cases.
//!
//! A map file ends with a CRC-32 of everything before it, so almost every raw
//! mutant is refused by the checksum alone. Two more targets get past it: one
//! puts the checksum right after mutating, one mutates the header JSON and the
//! blocks and then frames them as a valid file, so the header checks and the
//! block decoder see the mutants.

use std::path::Path;

use mlmap::config::RawConfig;
use mlmap_core::testing::fuzz::{CappedAlloc, Target};
use mlmap_core::{Scan, Transform, TRAVERSABILITY};

// No small input justifies a gigabyte: such a request aborts here on every machine.
#[global_allocator]
static ALLOC: CappedAlloc = CappedAlloc::new(1 << 30);

fn target(reader: &str) -> Target {
    Target::new(reader).dirs(env!("CARGO_MANIFEST_DIR"), env!("CARGO_TARGET_TMPDIR"))
}

/// Magic (8 bytes), format version (4), header length (8).
const PREFIX_LEN: usize = 20;
const CRC_LEN: usize = 4;

const SEMANTIC_CONFIG: &str = "resolution: 0.2\nblock_depth: 2\nnum_class: 3\nell: 0.5\nfree_resolution: 100\n";
const MULTILAYER_CONFIG: &str = "resolution: 0.25\nblock_depth: 2\nnum_class: 3\nell: 0.5\nfree_resolution: 100\n\
    seed: 3\nlayers:\n- {type: semantic}\n- {type: traversability, name: traversability, sources: [network]}\n\
    - {type: traversability, name: semantic_traversability, sources: [network, \
    {source: semantic, traversable: [1], untraversable: [2]}]}\n- {type: gaussian, name: friction}\n";

/// A map of `config` after one small labelled scan with traversability and friction.
fn map_file(config: &str) -> Vec<u8> {
    let mut cfg = RawConfig::default();
    cfg.load_str(config, "seed").unwrap();
    let mut map = mlmap::setup::new_map(&cfg).unwrap();
    let points: Vec<[f32; 3]> = (0..12).map(|i| [(i % 4) as f32 * 0.2, (i / 4) as f32 * 0.2, 0.0]).collect();
    let mut scan = Scan { points, to_map: Transform::default(), origin: [0.3, 0.3, 1.0], ..Default::default() };
    scan.labels = Some((0..12).map(|i| 1 + i % 2).collect());
    scan.set_field(TRAVERSABILITY, Some((0..12).map(|i| (i % 3 == 0) as u8 as f32).collect()));
    scan.set_field("friction", Some(vec![0.4; 12]));
    map.insert(&scan).unwrap();
    // Saved as the command saves maps, then read back as a file's bytes.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("seed.mlmap");
    mlmap::setup::save_map(&map, &path).unwrap();
    std::fs::read(&path).unwrap()
}

fn map_seeds() -> [Vec<u8>; 2] {
    [map_file(SEMANTIC_CONFIG), map_file(MULTILAYER_CONFIG)]
}

fn load(bytes: &[u8]) -> Result<(), String> {
    mlmap::setup::load_map_from_bytes(bytes).map(drop).map_err(|e| e.to_string())
}

/// `bytes` with its last four bytes replaced by the CRC-32 of the others.
fn resealed(bytes: &[u8]) -> Vec<u8> {
    let mut out = bytes.to_vec();
    if let Some(body_len) = out.len().checked_sub(CRC_LEN) {
        let crc = crc32fast::hash(&out[..body_len]);
        out[body_len..].copy_from_slice(&crc.to_le_bytes());
    }
    out
}

/// A map file's header JSON and blocks, without the framing.
fn unframed(file: &[u8]) -> Vec<u8> {
    file[PREFIX_LEN..file.len() - CRC_LEN].to_vec()
}

/// The file of this header JSON and these blocks: the header is the first JSON value
/// (all of it if none parses), then magic, version, header length and CRC are put around.
fn framed(unframed: &[u8], magic_and_version: &[u8]) -> Vec<u8> {
    let mut values = serde_json::Deserializer::from_slice(unframed).into_iter::<serde_json::Value>();
    let header_len = match values.next() {
        Some(Ok(_)) => values.byte_offset(),
        _ => unframed.len(),
    };
    let mut out = magic_and_version.to_vec();
    out.extend_from_slice(&(header_len as u64).to_le_bytes());
    out.extend_from_slice(unframed);
    out.extend_from_slice(&[0; CRC_LEN]);
    resealed(&out)
}

#[test]
fn map_files() {
    let [semantic, multilayer] = map_seeds();
    target("mlmap-map").seed(semantic).seed(multilayer).run(load);
}

#[test]
fn map_files_with_a_valid_checksum() {
    let [semantic, multilayer] = map_seeds();
    target("mlmap-map-resealed").seed(semantic).seed(multilayer).run(|bytes| load(&resealed(bytes)));
}

#[test]
fn map_headers_and_blocks_in_a_valid_frame() {
    let [semantic, multilayer] = map_seeds();
    let magic_and_version = semantic[..PREFIX_LEN - 8].to_vec();
    assert_eq!(framed(&unframed(&semantic), &magic_and_version), semantic, "framing gives back the file");
    target("mlmap-map-header")
        .seed(unframed(&semantic))
        .seed(unframed(&multilayer))
        .text()
        .run(move |bytes| load(&framed(bytes, &magic_and_version)));
}

/// A configuration as the command takes it: parsed, then turned into map parameters and an empty map.
fn build_map(text: &str) -> Result<(), String> {
    let mut cfg = RawConfig::default();
    cfg.load_str(text, "fuzz.yaml").map_err(|e| e.to_string())?;
    mlmap::setup::map_params(&cfg).map_err(|e| e.to_string())?;
    mlmap::setup::new_map(&cfg).map(drop).map_err(|e| e.to_string())
}

/// What a dataset file adds to a method file (as in `config/datasets/semantickitti_multilayer.yaml`):
/// the multilayer method's semantic source takes its class sets from the label set.
const DATASET_PART: &str = "\nnum_class: 20\nlabel_set: semantickitti\n";

#[test]
fn configuration_yaml() {
    let methods = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/methods");
    let mut files: Vec<_> = std::fs::read_dir(&methods).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    assert!(files.len() >= 5, "only {} method files in {}", files.len(), methods.display());
    let mut t = target("config-yaml").seed(MULTILAYER_CONFIG).text();
    for file in files {
        t = t.seed(std::fs::read_to_string(&file).unwrap() + DATASET_PART);
    }
    t.run(|bytes| build_map(std::str::from_utf8(bytes).map_err(|e| format!("not UTF-8: {e}"))?));
}
