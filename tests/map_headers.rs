//! A map file's header is checked as a configuration is, before anything is
//! allocated: a valid CRC does not make it honest. Each crafted header is an
//! error naming the file and what is wrong, never an abort.

use mlmap::config::RawConfig;
use mlmap_core::{Map, Scan};
use serde_json::Value;

fn map() -> Map {
    let mut cfg = RawConfig::default();
    cfg.load_str("resolution: 0.2\nblock_depth: 3\nnum_class: 3\nell: 0.5\nfree_resolution: 100\n", "test").unwrap();
    let mut map = mlmap::setup::new_map(&cfg).unwrap();
    let points: Vec<[f32; 3]> = (0..100).map(|i| [(i % 10) as f32 * 0.1, (i / 10) as f32 * 0.1, 0.0]).collect();
    let labels = Some(vec![1; points.len()]);
    map.insert(&Scan { points, labels, origin: [0.5, 0.5, 1.0], ..Default::default() }).unwrap();
    map
}

/// The file's parts: header JSON and the bytes after it (blocks), CRC left off.
fn split(bytes: &[u8]) -> (Value, Vec<u8>) {
    let len = u64::from_le_bytes(bytes[12..20].try_into().unwrap()) as usize;
    let header = serde_json::from_slice(&bytes[20..20 + len]).unwrap();
    (header, bytes[20 + len..bytes.len() - 4].to_vec())
}

/// A file with this header and these blocks, and a correct CRC.
fn join(original: &[u8], header: &Value, blocks: &[u8]) -> Vec<u8> {
    let json = serde_json::to_vec(header).unwrap();
    let mut out = original[..12].to_vec();
    out.extend_from_slice(&(json.len() as u64).to_le_bytes());
    out.extend_from_slice(&json);
    out.extend_from_slice(blocks);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

fn load_error(bytes: &[u8]) -> String {
    match mlmap::setup::load_map_from_bytes(bytes) {
        Ok(_) => panic!("a crafted header loaded"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn crafted_headers_are_errors_naming_what_is_wrong() {
    let good = mlmap_core::file::to_bytes(&map()).unwrap();
    let (header, blocks) = split(&good);
    assert!(mlmap::setup::load_map_from_bytes(&join(&good, &header, &blocks)).is_ok(), "the rebuilt file loads");
    let with = |edit: &dyn Fn(&mut Value)| {
        let mut h = header.clone();
        edit(&mut h);
        load_error(&join(&good, &h, &blocks))
    };
    type Edit = Box<dyn Fn(&mut Value)>;
    let cases: Vec<(&str, Edit)> = vec![
        ("channels", Box::new(|h| h["layers"][0]["channels"] = 2_000_000_000u64.into())),
        ("block_depth", Box::new(|h| h["params"]["geometry"]["block_depth"] = 12.into())),
        ("resolution", Box::new(|h| h["params"]["geometry"]["resolution"] = (-0.3).into())),
        ("ell", Box::new(|h| h["params"]["kernel"]["ell"] = 0.0.into())),
        ("sf2", Box::new(|h| h["params"]["kernel"]["sf2"] = (-5.0).into())),
        ("blocks", Box::new(|h| h["layers"][0]["blocks"] = 1_000_000_000u64.into())),
        ("class names", Box::new(|h| h["layers"][0]["params"]["class_names"] = serde_json::json!(["free", "a"]))),
    ];
    for (what, edit) in cases {
        let e = with(&*edit);
        let named = e.contains(what) || (what == "class names" && e.contains("class names for num_class"));
        assert!(named && e.contains("<memory>"), "{what}: {e}");
    }
    // Every block stored twice.
    let mut h = header.clone();
    let n = h["layers"][0]["blocks"].as_u64().unwrap();
    h["layers"][0]["blocks"] = (2 * n).into();
    let e = load_error(&join(&good, &h, &[blocks.clone(), blocks].concat()));
    assert!(e.contains("stored twice"), "{e}");
}

#[test]
fn layers_of_absurd_size_are_refused_before_allocating() {
    let mut cfg = RawConfig::default();
    cfg.load_str("num_class: 1099511627776\n", "test").unwrap();
    let e = mlmap::setup::new_map(&cfg).err().expect("2^40 classes").to_string();
    assert!(e.contains("semantic") && e.contains("65536"), "{e}");
}

#[test]
fn a_hundred_thousand_classes_are_refused_before_mapping() {
    let mut cfg = RawConfig::default();
    cfg.load_str("num_class: 100000\n", "test").unwrap();
    let e = mlmap::setup::new_map(&cfg).err().expect("100000 classes").to_string();
    assert!(e.contains("100000") && e.contains("65536"), "{e}");
}

/// `core::file`: saving and loading give the same bytes; a cut at every
/// length, a wrong magic or version and a flipped bit are errors naming the
/// file, never a panic.
#[test]
fn map_files_round_trip_and_any_damage_is_an_error() {
    let map = map();
    let bytes = mlmap_core::file::to_bytes(&map).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("toy.mlmap");
    mlmap::setup::save_map(&map, &path).unwrap();
    assert!(std::fs::read(&path).unwrap() == bytes, "save writes to_bytes");
    let back = mlmap::setup::load_map(&path).unwrap();
    assert!(mlmap_core::file::to_bytes(&back).unwrap() == bytes, "load gives the saved map");
    assert_eq!(back.scans(), 1);

    for cut in 0..bytes.len() {
        let e = load_error(&bytes[..cut]);
        assert!(e.contains("<memory>"), "cut at {cut}: {e}");
    }
    let damaged = |at: usize, value: u8| {
        let mut b = bytes.clone();
        b[at] = value;
        load_error(&b)
    };
    assert!(damaged(0, b'X').contains("bad magic"));
    assert!(damaged(8, 99).contains("format version 99"));
    let last_block_byte = bytes.len() - 5;
    assert!(damaged(last_block_byte, bytes[last_block_byte] ^ 1).contains("checksum"));
}

/// Saving reserves about the file's size: not every class's dense planes,
/// nor the planes the map holds (mostly zeros, which the file leaves out).
#[test]
fn saving_reserves_what_is_stored_not_the_dense_size() {
    let mut cfg = RawConfig::default();
    cfg.load_str("resolution: 0.2\nblock_depth: 6\nnum_class: 20\nell: 0.5\nfree_resolution: 100\n", "test").unwrap();
    let mut map = mlmap::setup::new_map(&cfg).unwrap();
    let points: Vec<[f32; 3]> =
        (0..100).map(|i| [3.0 + (i % 10) as f32 * 0.1, 3.0 + (i / 10) as f32 * 0.1, 3.0]).collect();
    let labels = Some(vec![1; points.len()]);
    map.insert(&Scan { points, labels, origin: [3.5, 3.5, 4.0], ..Default::default() }).unwrap();
    let bytes = mlmap_core::file::to_bytes(&map).unwrap();
    assert!(bytes.capacity() <= 2 * bytes.len(), "{} bytes reserved for {}", bytes.capacity(), bytes.len());
}
