//! Files this crate writes are read by Debian's octomap-tools (the reference
//! implementation), and `compare_octrees` finds no difference where there is none.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use octomap_bridge::OcTree;

/// Runs one of the octomap-tools, or returns `None` (saying so) if it is not installed.
fn run_tool(tool: &str, args: &[&Path]) -> Option<Output> {
    match Command::new(tool).args(args).output() {
        Ok(output) => {
            eprintln!(
                "$ {tool} {}\n  exit: {}\n  stdout: {:?}\n  stderr: {:?}",
                args.iter().map(|a| a.display().to_string()).collect::<Vec<_>>().join(" "),
                output.status,
                String::from_utf8_lossy(&output.stdout),
                String::from_utf8_lossy(&output.stderr),
            );
            Some(output)
        }
        Err(error) if error.kind() == std::io::ErrorKind::NotFound => {
            common::skip(&format!("{tool} is not installed (apt-get install octomap-tools)"));
            None
        }
        Err(error) => panic!("cannot run {tool}: {error}"),
    }
}

/// The divergence `compare_octrees` reports on its "KLD: <number>" line.
fn reported_kld(output: &Output) -> f64 {
    assert!(output.status.success(), "compare_octrees failed");
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    // It reports nodes missing from the second tree as errors but still prints a KLD.
    assert!(!stderr.contains("ERROR"), "compare_octrees reported: {stderr}");
    stdout
        .lines()
        .find_map(|line| line.trim().strip_prefix("KLD:"))
        .unwrap_or_else(|| panic!("no KLD line in {stdout:?}"))
        .trim()
        .parse()
        .unwrap_or_else(|error| panic!("unreadable KLD in {stdout:?}: {error}"))
}

#[test]
fn convert_octree_reads_our_bt_and_ot_files() {
    let dir = tempfile::tempdir().unwrap();
    let (our_bt, our_ot) = (dir.path().join("our.bt"), dir.path().join("our.ot"));
    let (x_ot, y_bt) = (dir.path().join("x.ot"), dir.path().join("y.bt"));
    let mut tree = common::sample_octree();
    tree.to_max_likelihood();
    tree.write_bt(&our_bt).unwrap();
    tree.write_ot(&our_ot).unwrap();

    let Some(bt_to_ot) = run_tool("convert_octree", &[&our_bt, &x_ot]) else {
        return;
    };
    assert!(bt_to_ot.status.success());
    let ot_to_bt = run_tool("convert_octree", &[&our_ot, &y_bt]).unwrap();
    assert!(ot_to_bt.status.success());

    // What liboctomap's tool wrote holds our leaves (it prunes .bt output, so compare
    // each of our leaves with what the converted tree finds there).
    let converted = OcTree::read_bt(&y_bt).unwrap();
    for leaf in tree.leaves().unwrap() {
        let found = converted.search(leaf.x, leaf.y, leaf.z).unwrap();
        approx::assert_abs_diff_eq!(found, leaf.occupancy(), epsilon = 1e-6);
    }
    assert_eq!(std::fs::read(&x_ot).unwrap(), std::fs::read(&our_ot).unwrap(), "x.ot == our.ot byte for byte");
}

#[test]
fn compare_octrees_finds_no_difference_between_equal_trees() {
    let dir = tempfile::tempdir().unwrap();
    let (our_bt, our_ot, x_ot) = (dir.path().join("our.bt"), dir.path().join("our.ot"), dir.path().join("x.ot"));
    let mut tree = common::sample_octree();
    tree.to_max_likelihood();
    tree.write_bt(&our_bt).unwrap();
    tree.write_ot(&our_ot).unwrap();
    // compare_octrees reads .ot files only; x.ot is liboctomap's reading of our .bt.
    let Some(conversion) = run_tool("convert_octree", &[&our_bt, &x_ot]) else {
        return;
    };
    assert!(conversion.status.success());

    let forward = run_tool("compare_octrees", &[&our_ot, &x_ot]).unwrap();
    assert_eq!(reported_kld(&forward), 0.0);
    let backward = run_tool("compare_octrees", &[&x_ot, &our_ot]).unwrap();
    assert_eq!(reported_kld(&backward), 0.0);

    // The parse is not trivially zero: the probabilistic tree differs from its .bt form.
    let probabilistic = dir.path().join("probabilistic.ot");
    common::sample_octree().write_ot(&probabilistic).unwrap();
    let different = run_tool("compare_octrees", &[&probabilistic, &x_ot]).unwrap();
    assert!(reported_kld(&different) > 0.0);
}

#[test]
fn convert_octree_reads_our_color_ot() {
    let dir = tempfile::tempdir().unwrap();
    let (color_ot, copy_ot) = (dir.path().join("color.ot"), dir.path().join("copy.ot"));
    common::sample_color_octree().write_ot(&color_ot).unwrap();
    let Some(output) = run_tool("convert_octree", &[&color_ot, &copy_ot]) else {
        return;
    };
    assert!(output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("ColorOcTree"));
    assert_eq!(std::fs::read(&copy_ot).unwrap(), std::fs::read(&color_ot).unwrap());
}
