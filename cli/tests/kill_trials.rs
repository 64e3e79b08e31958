//! `mlmap run` killed (SIGKILL) at 30 seeded moments over a folder that holds
//! a previous run's outputs: afterwards the folder holds exactly the previous
//! complete outputs or the new complete ones (map and summary agree), never a
//! mixture, and no temporary file; a stage left beside it by a killed run is
//! removed by the next run.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

const TRIALS: u32 = 30;

fn repo() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn run_command(out: &Path, scans: u32) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mlmap"));
    c.current_dir(repo())
        .args(["run", "--method", "config/methods/semantic_bki.yaml", "--dataset", "config/datasets/synthetic.yaml"])
        .args(["--set", &format!("synthetic.scans={scans}"), "--set", &format!("scan_num={scans}")])
        .args(["--set", "resolution=0.2", "--out"])
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    c
}

/// The folder's files, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

/// Which run's outputs `out` holds: the scan count of a map whose summary agrees with it.
fn complete_outputs(out: &Path) -> u64 {
    assert_eq!(listing(out), ["map.mlmap", "summary.json"], "not exactly one run's outputs");
    let map = mlmap::setup::load_map(&out.join("map.mlmap")).expect("the map loads");
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).expect("the summary parses");
    assert_eq!(summary["scans"].as_u64(), Some(map.scans()), "summary.json belongs to another map");
    assert_eq!(summary["cells"].as_u64(), Some(map.summary().cells as u64), "summary.json belongs to another map");
    map.scans()
}

/// A small seeded generator of kill moments (xorshift64*).
struct Moments(u64);

impl Moments {
    fn next_fraction(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn a_killed_run_leaves_the_previous_or_the_new_outputs_whole() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    assert!(run_command(&out, 2).status().unwrap().success());
    assert_eq!(complete_outputs(&out), 2);
    // How long a full run over the folder takes, so the kills spread over all of it.
    let t = Instant::now();
    assert!(run_command(&out, 3).status().unwrap().success());
    let full = t.elapsed();
    assert_eq!(complete_outputs(&out), 3);

    let mut moments = Moments(0x9e37_79b9_7f4a_7c15);
    let (mut previous, mut new) = (0, 0);
    for trial in 0..TRIALS {
        // Alternate the run that is interrupted, so each trial replaces the other's outputs.
        let before = complete_outputs(&out);
        let scans = if before == 3 { 2 } else { 3 };
        let mut child = run_command(&out, scans).spawn().unwrap();
        // From early in the run to past its end, where the outputs are swapped in.
        std::thread::sleep(full.mul_f64(0.3 + moments.next_fraction()));
        let _ = child.kill();
        child.wait().unwrap();
        let after = complete_outputs(&out);
        assert!(after == before || after == scans as u64, "trial {trial}: {after} scans");
        if after == before {
            previous += 1;
        } else {
            new += 1;
        }
        let litter: Vec<String> = listing(dir.path()).into_iter().filter(|n| n != "out").collect();
        assert!(litter.iter().all(|n| n.starts_with(".out.mlmap-stage-")), "trial {trial}: {litter:?}");
    }
    eprintln!("{TRIALS} kills: {previous} left the previous outputs, {new} the new ones");
    // The next run cleans up the stages of killed runs.
    assert!(run_command(&out, 2).status().unwrap().success());
    assert_eq!(listing(dir.path()), ["out"]);
    assert!(previous > 0, "no kill interrupted a run (the moments are too late)");
}
