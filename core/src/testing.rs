//! Test skips that CI turns into failures.

/// Says why a test returns early for lack of something outside the
/// repository (the shared data, a ROS master, onnxruntime, octomap-tools).
/// With `MLMAP_REQUIRE_DATA=1`, which `.ci/run` sets, it panics instead, so a
/// run that should have everything cannot pass by skipping.
pub fn skip(reason: &str) {
    if std::env::var("MLMAP_REQUIRE_DATA").is_ok_and(|v| v == "1") {
        panic!("MLMAP_REQUIRE_DATA=1 and this test would skip: {reason}");
    }
    eprintln!("SKIPPED {reason}");
}
