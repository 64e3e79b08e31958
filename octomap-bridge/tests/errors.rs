//! Bad input is an `Err` naming what was wrong (and the path, for files), never a crash.

mod common;

use std::fs;
use std::path::{Path, PathBuf};

use octomap_bridge::{AnyTree, ColorOcTree, Error, OcTree};

/// Every reader fails on `path`, each error's message naming the path.
fn assert_every_reader_fails(path: &Path) {
    let results =
        [OcTree::read_bt(path).map(|_| ()), AnyTree::read_ot(path).map(|_| ()), AnyTree::read(path).map(|_| ())];
    for result in results {
        let error = result.expect_err("a bad file must not read");
        let message = error.to_string();
        eprintln!("{message}");
        assert!(message.contains(&path.display().to_string()), "{message:?} must name the path");
    }
}

/// Valid .bt files to break: our own sample, and the shared ground truth
/// (a large real tree) when it is present.
fn valid_bts(dir: &Path) -> Vec<PathBuf> {
    let path = dir.join("sample.bt");
    common::sample_octree().write_bt(&path).unwrap();
    let mut files = vec![path];
    files.extend(common::shared_la3dm_map("sim_structured"));
    files
}

/// Where the body of a .bt file starts (after its `data` line).
fn body_start(bytes: &[u8]) -> usize {
    bytes.windows(5).position(|w| w == b"data\n").expect("a .bt header ends with `data`") + 5
}

/// Deterministic noise (xorshift64), so a failure can be reproduced.
fn random_bytes(length: usize, seed: u64) -> Vec<u8> {
    let mut state = seed;
    (0..length)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 24) as u8
        })
        .collect()
}

#[test]
fn a_missing_file_is_a_read_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("does-not-exist.bt");
    assert_every_reader_fails(&path);
    assert!(matches!(OcTree::read_bt(&path), Err(Error::Read { .. })));
}

#[test]
fn a_directory_is_a_read_error() {
    let dir = tempfile::tempdir().unwrap();
    assert_every_reader_fails(dir.path());
}

#[test]
fn truncated_copies_of_a_bt_file_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (file, valid) in valid_bts(dir.path()).iter().enumerate() {
        let bytes = fs::read(valid).unwrap();
        let body = body_start(&bytes);
        for length in [0, 10, body - 3, body, body + 1, body + 2, bytes.len() / 2, bytes.len() - 1] {
            let path = dir.path().join(format!("truncated-{file}-{length}.bt"));
            fs::write(&path, &bytes[..length]).unwrap();
            assert_every_reader_fails(&path);
        }
    }
}

#[test]
fn truncated_copies_of_an_ot_file_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("sample.ot");
    common::sample_color_octree().write_ot(&full).unwrap();
    let bytes = fs::read(&full).unwrap();
    for length in [1, bytes.len() / 3, bytes.len() - 1] {
        let path = dir.path().join(format!("truncated-{length}.ot"));
        fs::write(&path, &bytes[..length]).unwrap();
        assert_every_reader_fails(&path);
    }
}

#[test]
fn random_bytes_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("random.bt");
    fs::write(&path, random_bytes(65_536, 0x9e37_79b9_7f4a_7c15)).unwrap();
    assert_every_reader_fails(&path);
}

#[test]
fn random_bytes_after_a_valid_header_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (seed, first_line) in [(1, "# Octomap OcTree binary file"), (2, "# Octomap OcTree file")] {
        let path = dir.path().join(format!("noise-{seed}"));
        let mut bytes = format!("{first_line}\nid OcTree\nsize 171287\nres 0.1\ndata\n").into_bytes();
        bytes.extend(random_bytes(65_536, seed));
        fs::write(&path, bytes).unwrap();
        assert_every_reader_fails(&path);
    }
}

#[test]
fn an_endless_chain_of_inner_nodes_is_refused() {
    // liboctomap's reader would recurse as long as the bits say "has children".
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("deep.bt");
    let mut bytes = b"# Octomap OcTree binary file\nid OcTree\nsize 4000000\nres 0.1\ndata\n".to_vec();
    bytes.extend(std::iter::repeat_n(0xff, 1 << 20));
    fs::write(&path, bytes).unwrap();
    let error = OcTree::read_bt(&path).unwrap_err();
    assert!(error.to_string().contains("depth 17"), "{error}");
}

#[test]
fn a_bt_with_a_wrong_header_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (file, valid) in valid_bts(dir.path()).iter().enumerate() {
        let original = fs::read(valid).unwrap();
        let header_end = body_start(&original);
        let header = String::from_utf8(original[..header_end].to_vec()).unwrap();
        let size_line = header.lines().find(|line| line.starts_with("size ")).unwrap().to_owned();
        let size: usize = size_line[5..].parse().unwrap();
        let broken_headers = [
            ("# Octomap OcTree binary file", "# Octomap OcTree binari file".to_string()),
            ("id OcTree", "id Nonsense".to_string()),
            ("id OcTree", "id ColorOcTree".to_string()),
            ("res 0.1", "res 0".to_string()),
            ("res 0.1", "res nan".to_string()),
            (size_line.as_str(), format!("size {}", size + 1)),
            (size_line.as_str(), format!("size {}", size - 1)),
            ("data\n", "dat\n".to_string()),
        ];
        for (index, (from, to)) in broken_headers.iter().enumerate() {
            assert!(header.contains(from), "{}: {from:?}", valid.display());
            let mut bytes = header.replacen(from, to, 1).into_bytes();
            bytes.extend_from_slice(&original[header_end..]);
            let path = dir.path().join(format!("wrong-header-{file}-{index}.bt"));
            fs::write(&path, bytes).unwrap();
            let error = OcTree::read_bt(&path).unwrap_err();
            eprintln!("{to:?}: {error}");
            assert!(error.to_string().contains(&path.display().to_string()));
        }
    }
}

#[test]
fn writing_into_a_missing_directory_is_a_write_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no-such-dir").join("map.bt");
    let mut tree = common::sample_octree();
    for result in [tree.write_bt(&path), tree.write_ot(&path)] {
        let error = result.unwrap_err();
        assert!(matches!(error, Error::Write { .. }));
        assert!(error.to_string().contains(&path.display().to_string()), "{error}");
    }
}

#[test]
fn bad_arguments_are_refused() {
    for resolution in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        assert!(matches!(OcTree::new(resolution), Err(Error::InvalidResolution(_))));
        assert!(matches!(ColorOcTree::new(resolution), Err(Error::InvalidResolution(_))));
    }
    let mut tree = OcTree::new(0.1).unwrap();
    for [x, y, z] in [[1e9, 0.0, 0.0], [f64::NAN, 0.0, 0.0], [0.0, f64::NEG_INFINITY, 0.0]] {
        assert!(matches!(tree.set_node_log_odds(x, y, z, 1.0), Err(Error::OutOfBounds { .. })));
        assert_eq!(tree.search(x, y, z), None);
    }
    assert!(matches!(tree.set_node_log_odds(0.0, 0.0, 0.0, f32::NAN), Err(Error::InvalidLogOdds(_))));
    for probability in [0.0, 1.0, -0.5, f64::NAN] {
        assert!(matches!(tree.set_prob_hit(probability), Err(Error::InvalidProbability { .. })));
        assert!(tree.set_occupancy_thres(probability).is_err());
    }
    assert_eq!(tree.size(), 0, "refused calls change nothing");
}

#[test]
fn sensor_model_setters_and_getters_agree() {
    let mut tree = OcTree::new(0.1).unwrap();
    tree.set_prob_hit(0.8).unwrap();
    tree.set_prob_miss(0.3).unwrap();
    tree.set_clamping_thres_min(0.2).unwrap();
    tree.set_clamping_thres_max(0.9).unwrap();
    tree.set_occupancy_thres(0.6).unwrap();
    let read_back = [
        tree.prob_hit(),
        tree.prob_miss(),
        tree.clamping_thres_min(),
        tree.clamping_thres_max(),
        tree.occupancy_thres(),
    ];
    for (got, want) in read_back.into_iter().zip([0.8, 0.3, 0.2, 0.9, 0.6]) {
        approx::assert_abs_diff_eq!(got, want, epsilon = 1e-6);
    }
    // Setting a log-odds outside the clamping range stores the clamp.
    tree.set_node_log_odds(0.05, 0.05, 0.05, 10.0).unwrap();
    approx::assert_abs_diff_eq!(tree.search(0.05, 0.05, 0.05).unwrap(), 0.9, epsilon = 1e-6);
}

#[test]
fn single_byte_mutations_read_or_fail_but_never_crash() {
    let dir = tempfile::tempdir().unwrap();
    let mut tree = common::sample_color_octree();
    let (bt, ot) = (dir.path().join("sample.bt"), dir.path().join("sample.ot"));
    common::sample_octree().write_bt(&bt).unwrap();
    tree.write_ot(&ot).unwrap();
    let noise = random_bytes(4096, 7);
    for original in [bt, ot] {
        let bytes = fs::read(&original).unwrap();
        let mutated = dir.path().join("mutated");
        for (round, pair) in noise.chunks_exact(2).enumerate().take(1000) {
            let mut copy = bytes.clone();
            let position = (usize::from(pair[0]) * 251 + round) % copy.len();
            copy[position] ^= pair[1] | 1;
            fs::write(&mutated, &copy).unwrap();
            // Either outcome is fine; reaching the next round is the test.
            let _ = AnyTree::read(&mutated);
        }
    }
}
