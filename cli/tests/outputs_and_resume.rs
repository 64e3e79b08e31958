//! Outputs are written atomically: an export that fails part-way (here: the
//! file-size limit is hit, as on a full disk) leaves the previous file as it
//! was and no temporary file beside it. A saved map can be continued.

use std::path::Path;
use std::process::Command;

mod common;

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap()
}

fn mlmap(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_mlmap")).args(args).current_dir(repo()).output().expect("runs mlmap")
}

/// `mlmap` with a file-size limit of `blocks` × 512 bytes; SIGXFSZ ignored, so writes fail with EFBIG.
fn mlmap_limited(blocks: u32, args: &[&str]) -> std::process::Output {
    let quoted: Vec<String> = args.iter().map(|a| format!("'{a}'")).collect();
    let script =
        format!("trap '' XFSZ; ulimit -f {blocks}; exec '{}' {}", env!("CARGO_BIN_EXE_mlmap"), quoted.join(" "));
    Command::new("bash").args(["-c", &script]).current_dir(repo()).output().expect("runs bash")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn a_failed_export_keeps_the_previous_file() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let out = mlmap(&[
        "run",
        "--dataset",
        "config/datasets/synthetic.yaml",
        "--set",
        "scan_num=1",
        "--set",
        "synthetic.scans=1",
        "--set",
        "resolution=0.5",
        "--out",
        s(&run),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let map = run.join("map.mlmap");
    let exports = dir.path().join("exports");
    std::fs::create_dir(&exports).unwrap();
    for (format, name) in [("ply", "map.ply"), ("bt", "map.bt"), ("ot", "map.ot")] {
        let file = exports.join(name);
        let out = mlmap(&["export", s(&map), "--format", format, "--out", s(&file)]);
        assert!(out.status.success(), "{format}: {}", String::from_utf8_lossy(&out.stderr));
        let before = std::fs::read(&file).unwrap();
        assert!(before.len() > 8192, "{format}: {} bytes is too small to cut", before.len());
        let out = mlmap_limited(4, &["export", s(&map), "--format", format, "--out", s(&file)]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{format}: the limited export succeeded");
        assert!(err.contains(name), "{format}: the error does not name the file: {err}");
        assert_eq!(std::fs::read(&file).unwrap(), before, "{format}: the previous file was damaged");
    }
    let left: Vec<_> = std::fs::read_dir(&exports).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left.len(), 3, "temporary files were left: {left:?}");
}

/// `mlmap run` of a method and dataset into `out`, with `--set`s and extra arguments.
fn run(method: &str, dataset: &str, out: &Path, sets: &[&str], extra: &[&str]) -> std::process::Output {
    let mut args = vec!["run", "--method", method, "--dataset", dataset];
    for set in sets {
        args.extend_from_slice(&["--set", set]);
    }
    args.extend_from_slice(&["--out", s(out)]);
    args.extend_from_slice(extra);
    mlmap(&args)
}

/// Three scans at once, and one then the other two through `--resume`, give
/// the same map bit for bit; a map made with another `ell` is refused, naming
/// the kernel.
fn resumes_exactly(method: &str, dataset: &str, sets: &[&str], extra: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let (whole, half, rest) = (dir.path().join("whole"), dir.path().join("half"), dir.path().join("rest"));
    let with = |scans: &'static str| -> Vec<&str> { [sets, &[scans]].concat() };
    for (out, scans) in [(&whole, "scan_num=3"), (&half, "scan_num=1")] {
        let o = run(method, dataset, out, &with(scans), extra);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let saved = half.join("map.mlmap");
    let resume = [extra, &["--resume", s(&saved)]].concat();
    let o = run(method, dataset, &rest, &with("scan_num=3"), &resume);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (std::fs::read(whole.join("map.mlmap")).unwrap(), std::fs::read(rest.join("map.mlmap")).unwrap());
    assert!(a == b, "{dataset}: the resumed map differs from the uninterrupted one");

    let o = run(method, dataset, &dir.path().join("bad"), &[&with("scan_num=3")[..], &["ell=0.5"]].concat(), &resume);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("cannot continue") && err.contains("kernel"), "{err}");
}

/// `mlmap run --resume` continues a saved map of the synthetic world's
/// multilayer configuration (semantics, traversability, the sampled coupling).
#[test]
fn a_resumed_run_gives_the_uninterrupted_map() {
    resumes_exactly("config/methods/multilayer.yaml", "config/datasets/synthetic.yaml", &["resolution=0.3"], &[]);
}

/// The same on SemanticKITTI as the original `kitti_node` maps it.
#[test]
fn a_resumed_semantickitti_run_gives_the_uninterrupted_map() {
    if common::shared_data("semantickitti/sequences/08").is_none() {
        return;
    }
    resumes_exactly(
        "config/methods/bgkoctomap.yaml",
        "config/datasets/semantickitti_08.yaml",
        &["resolution=0.3"],
        &["--original", "kitti_node"],
    );
}

/// Parameters that would exhaust memory or threads are refused before any
/// work, naming the parameter, instead of aborting.
#[test]
fn absurd_sizes_are_errors_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let synthetic = ["run", "--dataset", "config/datasets/synthetic.yaml", "--set", "synthetic.scans=1"];
    for (extra, word) in [
        (vec!["--set", "num_class=1099511627776"], "65536"),
        (vec!["--set", "num_class=100000"], "65536"),
        (vec!["--set", "free_resolution=0.0001", "--set", "max_range=-1"], "free_resolution"),
    ] {
        let mut args = synthetic.to_vec();
        args.extend(extra.iter().copied());
        args.extend(["--out", s(&out)]);
        let o = mlmap(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(word), "{extra:?}: {err}");
        assert!(o.status.code() == Some(1), "{extra:?}: not a clean error exit: {:?}", o.status);
    }
    let o = mlmap(&["--threads", "100000", "info", "whatever.mlmap"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.code() == Some(1) && err.contains("--threads 100000"), "{err}");
}

/// A folder the run cannot write into is found before any scan is mapped
/// (`/proc/self` exists and takes no files, for root too).
#[test]
fn an_unwritable_output_folder_is_found_before_mapping() {
    let o = mlmap(&["run", "--dataset", "config/datasets/synthetic.yaml", "--out", "/proc/self"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("cannot write into /proc/self"), "{err}");
}
