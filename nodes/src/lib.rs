//! ROS 1 nodes of mlmap, built on rosrust: the original executables
//! (`la3dm_server` / `bgkoctomap_server`, `bgkoctomap_static_node`,
//! `cassie_node`, `kitti_node`, `tartanair_node`, `bgkoctomap_semantics_node`),
//! the general `mlmap_node`, `mlmap-play`, and the TF helpers `pose_to_tf`
//! and `static_tf`.
//! See `docs/ros.md` for topics, parameters and launch files.

pub mod cloud;
pub mod dataset_node;
pub mod drawings;
pub mod ingest;
pub mod live;
pub mod markers;
pub mod msg;
pub mod occupancy_server;
pub mod octomap_topic;
pub mod params;
pub mod server;
pub mod stats;
pub mod tf;

/// Initialises ROS as `name` and runs `body`; a startup error is logged and exits with status 1.
pub fn run_node(name: &str, body: impl FnOnce() -> anyhow::Result<()>) {
    mlmap::allocator::keep_freed_buffers();
    rosrust::init(name);
    if let Err(e) = body() {
        rosrust::ros_err!("{name}: {e:#}");
        eprintln!("{name}: {e:#}");
        std::process::exit(1);
    }
}
