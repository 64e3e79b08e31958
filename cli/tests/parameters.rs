//! What ran is shown: `mlmap run` prints each parameter with its source, says
//! which value won where a method and a dataset file disagree, and writes the
//! same into summary.json.

mod common;

use std::process::Command;

use common::repo;

#[test]
fn a_method_and_a_dataset_that_disagree_say_which_value_won_and_why() {
    let tmp = tempfile::tempdir().unwrap();
    let method = tmp.path().join("method.yaml");
    std::fs::write(&method, "resolution: 0.3\nnum_class: 20\nell: 0.3\ntopic: /occupied_cells_vis_array\n").unwrap();
    let out = tmp.path().join("run");
    let (m, o) = (method.to_str().unwrap(), out.to_str().unwrap());
    let args = ["run", "--method", m, "--dataset", "config/datasets/synthetic.yaml", "--set", "scan_num=2", "--out", o];
    let run = Command::new(env!("CARGO_BIN_EXE_mlmap")).args(args).current_dir(repo()).output().unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");

    let note = stderr.lines().find(|l| l.contains("`num_class`")).unwrap_or_else(|| panic!("no note: {stderr}"));
    assert!(note.contains("14 from config/datasets/synthetic.yaml overrides 20 from"), "{note}");
    assert!(note.contains("method.yaml") && note.contains("the dataset file overrides the method file"), "{note}");
    let note = stderr.lines().find(|l| l.contains("`scan_num`")).unwrap_or_else(|| panic!("no note: {stderr}"));
    assert!(note.contains("2 from --set overrides 20") && note.contains("--set overrides the files"), "{note}");

    let line = |key: &str| {
        stderr
            .lines()
            .find(|l| l.trim_start().starts_with(key))
            .unwrap_or_else(|| panic!("{key}: {stderr}"))
            .to_string()
    };
    assert!(
        line("resolution").contains("0.3") && line("resolution").ends_with("method.yaml"),
        "{}",
        line("resolution")
    );
    assert!(line("topic").contains("not used here: read by the ROS nodes"), "{}", line("topic"));

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let p = &summary["parameters"];
    assert_eq!(p["num_class"]["value"], 14);
    assert_eq!(p["num_class"]["from"], "config/datasets/synthetic.yaml");
    assert_eq!(p["scan_num"]["from"], "--set");
    assert!(p["ell"]["from"].as_str().unwrap().ends_with("method.yaml"));
    assert_eq!(summary["scans"], 2, "{summary}");
}
