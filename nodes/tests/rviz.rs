//! RViz under Xvfb shows the semantic map from a launch file
//! (`semantics_static.launch rviz:=true`): the test saves a screenshot to
//! `target/rviz/semantic_map.png` and checks that the class colours cover a
//! real part of the picture.

mod common;

use std::path::Path;
use std::process::{Command, Stdio};

use common::*;

fn have(tool: &str) -> bool {
    Command::new("which").arg(tool).stdout(Stdio::null()).status().is_ok_and(|s| s.success())
}

/// Share of pixels in a saturated colour (the background, grid and panels are grey).
fn coloured_share(png: &Path) -> f64 {
    let img = image::open(png).expect("screenshot").to_rgb8();
    let n = img.pixels().filter(|p| {
        let [r, g, b] = p.0.map(i32::from);
        (r - g).abs().max((g - b).abs()).max((r - b).abs()) > 60
    });
    n.count() as f64 / (img.width() * img.height()) as f64
}

#[test]
fn rviz_shows_the_semantic_map() {
    let Some(_guard) = master_or_skip("rviz_shows_the_semantic_map") else { return };
    if !["xvfb-run", "rviz", "import", "roslaunch"].iter().all(|t| have(t)) {
        mlmap_core::testing::skip(
            "rviz_shows_the_semantic_map: xvfb-run, rviz, import or roslaunch is missing (scripts/setup.sh)",
        );
        return;
    }
    let root = repo();
    if !root.join(".build/ros/lib/mlmap/bgkoctomap_semantics_node").exists()
        || shared_data("la3dm-sim/sim_unstructured_annotated").is_none()
    {
        mlmap_core::testing::skip(
            "rviz_shows_the_semantic_map: run scripts/setup.sh, and ../shared/data must be present",
        );
        return;
    }
    let out = root.join("target/rviz");
    std::fs::create_dir_all(&out).unwrap();
    let shot = out.join("semantic_map.png");
    let _ = std::fs::remove_file(&shot);
    // Three screenshots, 10 s apart: a slow machine may need longer to start RViz and draw.
    let shots: Vec<_> = (0..3).map(|i| out.join(format!("shot_{i}.png"))).collect();
    for p in &shots {
        let _ = std::fs::remove_file(p);
    }
    let script = format!(
        ". scripts/ros-env.sh; roslaunch mlmap semantics_static.launch rviz:=true > '{log}' 2>&1 & P=$!; \
         for f in {files}; do sleep 10; import -window root \"$f\"; done; kill -INT $P; wait $P",
        log = out.join("roslaunch.log").display(),
        files = shots.iter().map(|p| format!("'{}'", p.display())).collect::<Vec<_>>().join(" "),
    );
    let status = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1024x768x24", "bash", "-c", &script])
        .current_dir(&root)
        .status()
        .expect("xvfb-run");
    let taken: Vec<_> = shots.iter().filter(|p| p.exists()).collect();
    assert!(!taken.is_empty(), "no screenshot was taken (xvfb-run: {status})");
    let (best, share) =
        taken.iter().map(|p| (p, coloured_share(p))).max_by(|a, b| a.1.total_cmp(&b.1)).expect("a screenshot");
    std::fs::copy(best, &shot).unwrap();
    eprintln!("screenshot {} : {:.1} % of the pixels in class colours", shot.display(), 100.0 * share);
    assert!(share > 0.02, "the semantic map is not on the screen ({:.2} % coloured)", 100.0 * share);
}
