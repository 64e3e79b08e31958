//! The `mlmap` command as a user runs it: JSON summaries and one-line errors.

mod common;

use std::process::Command;

use common::{repo, shared_data};
use serde_json::Value;

fn mlmap(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_mlmap")).args(args).current_dir(repo()).output().expect("runs");
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

fn json(args: &[&str]) -> Value {
    let (ok, out, err) = mlmap(args);
    assert!(ok, "mlmap {args:?} failed: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("not JSON ({e}): {out}"))
}

const METHOD: &str = "config/methods/semantic_bki.yaml";
const TOY: &str = "config/datasets/sim_unstructured_annotated.yaml";

#[test]
fn run_query_info_and_bench_print_their_json() {
    if shared_data("la3dm-sim/sim_unstructured_annotated").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let run = json(&["run", "--method", METHOD, "--dataset", TOY, "--set", "compat=la3dm", "--out", out, "--json"]);
    assert_eq!(run["scans"], 12);
    assert_eq!(run["blocks"], 3374);
    assert_eq!(run["cells"], 215_936);
    for k in ["occupied", "free", "unknown"] {
        assert!(run["states"][k].is_u64(), "{run}");
    }
    assert!(run["classes"]["2"].as_u64().unwrap() > 20_000);
    let map = run["map"].as_str().unwrap().to_string();
    assert!(dir.path().join("summary.json").is_file());

    let q = json(&["query", "--map", &map, "--point", "1.45,1.45,0.25", "--json"]);
    let s = &q["layers"]["semantic"];
    assert_eq!(s["state"], "occupied");
    assert_eq!(s["class"], 3);
    assert_eq!(s["probabilities"].as_array().unwrap().len(), 4);

    let info = json(&["info", &map, "--json"]);
    assert_eq!(info["cells"], 215_936);
    assert!(info["bytes_per_cell"].as_f64().unwrap() < 20.0);

    let b = json(&["bench", "--method", METHOD, "--dataset", TOY, "--set", "scan_num=3", "--json"]);
    for k in ["median", "min", "max"] {
        assert!(b["per_scan_ms"][k].as_f64().unwrap() > 0.0);
    }
    assert_eq!(b["scans"], 3);
    assert!(b["peak_rss_mb"].as_f64().unwrap() > 0.0 && b["cells"].as_u64().unwrap() > 0);
    assert_eq!(b["layers"], serde_json::json!(["semantic"]));
    // Three scans: three tenths, the blocks growing to the map's.
    assert_eq!(b["per_scan_ms"]["deciles"].as_array().unwrap().len(), 3);
    let blocks: Vec<u64> = b["blocks_by_decile"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
    assert!(blocks.len() == 3 && blocks.windows(2).all(|w| w[0] <= w[1]), "{blocks:?}");
    assert_eq!(blocks[2], b["blocks"].as_u64().unwrap());
    assert!(b["map_file"]["bytes"].as_u64().unwrap() > 0 && b["map_file"]["load_s_per_gb"].as_f64().unwrap() > 0.0);
    assert_eq!(b["parameters"]["scan_num"]["from"], "--set");
}

#[test]
fn occupancy_queries_report_probability_and_variance() {
    if shared_data("la3dm-sim/sim_structured").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let run = json(&[
        "run",
        "--method",
        "config/methods/la3dm_bgkoctomap.yaml",
        "--dataset",
        "config/datasets/sim_structured.yaml",
        "--out",
        out,
        "--json",
    ]);
    assert!(run["states"]["occupied"].as_u64().unwrap() > 10_000);
    let map = run["map"].as_str().unwrap();
    let q = json(&["query", "--map", map, "--point", "1.0,1.0,0.1", "--json"]);
    let o = &q["layers"]["occupancy"];
    assert!(o["state"].is_string());
    if o["state"] != "unknown" {
        assert!(o["p"].is_f64() && o["variance"].is_f64());
    }
}

#[test]
fn errors_are_one_line_naming_the_bad_input() {
    let cases: &[(&[&str], &str)] = &[
        (&["run", "--method", METHOD, "--dataset", "config/datasets/nope.yaml", "--out", "/tmp/x"], "nope.yaml"),
        (&["run", "--method", METHOD, "--dataset", TOY, "--set", "resolutoin=0.1", "--out", "/tmp/x"], "resolutoin"),
        (&["query", "--map", "missing.mlmap", "--point", "0,0,0"], "missing.mlmap"),
        (&["query", "--map", "missing.mlmap", "--point", "0,zero,0"], "zero"),
    ];
    for (args, word) in cases {
        let (ok, _, err) = mlmap(args);
        assert!(!ok, "{args:?} succeeded");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("error: ") && err.contains(word), "{args:?}: {err}");
    }
}

#[test]
fn a_malformed_pcd_is_reported_with_its_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad_1.pcd"), "VERSION 0.7\nFIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3 1\n4 5\n").unwrap();
    let cfg = dir.path().join("d.yaml");
    std::fs::write(&cfg, "format: pcd\ndir: .\nprefix: bad\nscan_num: 1\nnum_class: 4\n").unwrap();
    let (ok, _, err) =
        mlmap(&["run", "--dataset", cfg.to_str().unwrap(), "--out", dir.path().join("o").to_str().unwrap()]);
    assert!(!ok);
    assert!(err.contains("bad_1.pcd"), "{err}");
}
