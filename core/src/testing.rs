//! Test skips that CI turns into failures, and that the test command counts.

/// Says why a test returns early for lack of something outside the
/// repository (the shared data, a ROS master, onnxruntime, octomap-tools).
/// With `MLMAP_REQUIRE_DATA=1`, which `.ci/run` sets, it panics instead, so a
/// run that should have everything cannot pass by skipping.
pub fn skip(reason: &str) {
    if std::env::var("MLMAP_REQUIRE_DATA").is_ok_and(|v| v == "1") {
        panic!("MLMAP_REQUIRE_DATA=1 and this test would skip: {reason}");
    }
    eprintln!("SKIPPED {reason}");
    // The harness hides a passing test's output; the test command reads this file.
    if let Some(log) = std::env::var_os("MLMAP_SKIP_LOG") {
        use std::io::Write;
        // One write per line: tests skip in parallel, and an appended write is not split.
        let line = format!("{}\n", reason.replace('\n', " "));
        if let Ok(mut f) = std::fs::OpenOptions::new().create(true).append(true).open(log) {
            let _ = f.write_all(line.as_bytes());
        }
    }
}

pub mod fuzz;
