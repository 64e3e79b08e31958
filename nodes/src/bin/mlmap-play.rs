//! `mlmap play` (this binary, run through `mlmap play` or directly): publishes
//! a dataset from disk as `sensor_msgs/PointCloud2` + TF at a chosen rate, so
//! the nodes can be tried without a robot.
//!
//! Each scan goes out as a cloud in the map frame (points transformed exactly
//! as the offline mapper does, so a node maps them bit-identically), with
//! `label`, `traversability` and scalar fields as FLOAT32 channels, and a TF
//! `map → sensor` whose translation is the sensor origin (the node's
//! `sensor_frame`), stamped like the cloud.

use mlmap_core::TRAVERSABILITY;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{anyhow, Result};
use clap::Parser;
use mlmap_nodes::cloud::encode;
use mlmap_nodes::msg::geometry_msgs::TransformStamped;
use mlmap_nodes::msg::sensor_msgs::PointCloud2;
use mlmap_nodes::msg::std_srvs::{Trigger, TriggerReq};
use mlmap_nodes::msg::tf2_msgs::TFMessage;
use mlmap_nodes::msg::visualization_msgs::MarkerArray;

#[derive(Parser)]
#[command(name = "mlmap play", about = "Publish a dataset as PointCloud2 + TF (needs a ROS master)")]
struct Args {
    /// Method YAML (config/methods/*.yaml), for the dataset's parameters.
    #[arg(long)]
    method: Option<PathBuf>,
    /// Dataset YAML (config/datasets/*.yaml).
    #[arg(long)]
    dataset: PathBuf,
    /// Override a parameter: --set key=value (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Scans per second.
    #[arg(long, default_value_t = 2.0)]
    rate: f64,
    /// Cloud topic.
    #[arg(long, default_value = "cloud_in")]
    topic: String,
    /// Map frame (the clouds' frame_id).
    #[arg(long, default_value = "map")]
    frame: String,
    /// Frame published at the sensor origin.
    #[arg(long, default_value = "sensor")]
    sensor_frame: String,
    /// Seconds to wait for a subscriber before publishing (0: do not wait).
    #[arg(long, default_value_t = 10.0)]
    wait: f64,
    /// Subscribe to every MarkerArray topic on the master while playing, as
    /// RViz showing everything would (for benchmarks).
    #[arg(long)]
    subscribe_markers: bool,
    /// After playing, wait for this node's markers to catch up and print the
    /// JSON of its `~stats` service (e.g. /mlmap_node).
    #[arg(long, value_name = "NODE")]
    stats: Option<String>,
}

/// Subscribes to every `visualization_msgs/MarkerArray` topic the master knows.
fn subscribe_markers() -> Result<Vec<rosrust::Subscriber>> {
    let topics = rosrust::topics().map_err(|e| anyhow!("cannot list topics: {e}"))?;
    let arrays: Vec<String> =
        topics.into_iter().filter(|t| t.datatype == "visualization_msgs/MarkerArray").map(|t| t.name).collect();
    rosrust::ros_info!("subscribing to {} marker topics: {}", arrays.len(), arrays.join(", "));
    arrays
        .iter()
        .map(|t| rosrust::subscribe(t, 100, |_: MarkerArray| {}).map_err(|e| anyhow!("subscribe {t}: {e}")))
        .collect()
}

/// The node's `~stats` once its markers have caught up with every cloud it mapped.
fn node_stats(node: &str, scans: usize) -> Result<String> {
    let name = format!("{}/stats", node.trim_end_matches('/'));
    let client = rosrust::client::<Trigger>(&name).map_err(|e| anyhow!("{name}: {e}"))?;
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let reply =
            client.req(&TriggerReq {}).map_err(|e| anyhow!("{name}: {e}"))?.map_err(|e| anyhow!("{name}: {e}"))?;
        let v: serde_json::Value = serde_json::from_str(&reply.message).map_err(|e| anyhow!("{name}: {e}"))?;
        let settled =
            v["received"].as_u64() == Some(scans as u64) && v["latency_samples"].as_u64() == v["mapped"].as_u64();
        if settled || Instant::now() > deadline {
            return Ok(reply.message);
        }
        std::thread::sleep(Duration::from_millis(500));
    }
}

fn stamp_after(start: rosrust::Time, seconds: f64) -> rosrust::Time {
    let ns = start.sec as u64 * 1_000_000_000 + start.nsec as u64 + (seconds * 1e9) as u64;
    rosrust::Time { sec: (ns / 1_000_000_000) as u32, nsec: (ns % 1_000_000_000) as u32 }
}

fn run(args: Args) -> Result<()> {
    let cfg = mlmap::config::load(args.method.as_deref(), Some(&args.dataset), &args.sets)?;
    for w in &cfg.warnings {
        rosrust::ros_warn!("{w}");
    }
    let scans = mlmap::dataset::open(&cfg)?;
    let clouds = rosrust::publish::<PointCloud2>(&args.topic, 1000).map_err(|e| anyhow!("advertise: {e}"))?;
    let tf = rosrust::publish::<TFMessage>("/tf", 100).map_err(|e| anyhow!("advertise /tf: {e}"))?;
    if args.wait > 0.0 {
        clouds
            .wait_for_subscribers(Some(Duration::from_secs_f64(args.wait)))
            .map_err(|e| anyhow!("no subscriber on {} after {} s: {e}", args.topic, args.wait))?;
        // The mapper's TF listener must be connected too, or the first transforms are lost.
        tf.wait_for_subscribers(Some(Duration::from_secs_f64(args.wait)))
            .map_err(|e| anyhow!("no subscriber on /tf after {} s: {e}", args.wait))?;
        std::thread::sleep(Duration::from_millis(300));
    }
    let _markers = if args.subscribe_markers { subscribe_markers()? } else { Vec::new() };
    if args.subscribe_markers {
        // Let the node see the subscribers (and send the whole, still empty, map) first.
        std::thread::sleep(Duration::from_secs(1));
    }
    let period = 1.0 / args.rate.max(1e-3);
    let (start, wall) = (rosrust::now(), Instant::now());
    for i in 0..scans.len() {
        let scan = scans.scan(i).map_err(|e| anyhow!("scan {i}: {e}"))?;
        let stamp = stamp_after(start, i as f64 * period);
        let points = scan.map_points();
        let labels: Option<Vec<f32>> = scan.labels.as_ref().map(|l| l.iter().map(|&v| v as f32).collect());
        let mut channels: Vec<(&str, &[f32])> = Vec::new();
        if let Some(l) = &labels {
            channels.push(("label", l));
        }
        if let Some(t) = scan.field(TRAVERSABILITY) {
            channels.push(("traversability", t));
        }
        for (name, v) in &scan.fields {
            channels.push((name, v));
        }
        let mut t = TransformStamped::default();
        t.header.frame_id = args.frame.clone();
        t.header.stamp = stamp;
        t.child_frame_id = args.sensor_frame.clone();
        let [x, y, z] = scan.origin;
        (t.transform.translation.x, t.transform.translation.y, t.transform.translation.z) = (x, y, z);
        t.transform.rotation.w = 1.0;
        tf.send(TFMessage { transforms: vec![t] }).map_err(|e| anyhow!("publish /tf: {e}"))?;
        std::thread::sleep(Duration::from_millis(20));
        let cloud = encode(&args.frame, stamp, &points, &channels);
        clouds.send(cloud).map_err(|e| anyhow!("publish {}: {e}", args.topic))?;
        rosrust::ros_info!("scan {}/{}: {} points", i + 1, scans.len(), points.len());
        let next = Duration::from_secs_f64((i + 1) as f64 * period);
        if let Some(wait) = next.checked_sub(wall.elapsed()) {
            std::thread::sleep(wait);
        }
    }
    // Let the last messages drain before the connections close.
    std::thread::sleep(Duration::from_secs(1));
    if let Some(node) = &args.stats {
        println!("{}", node_stats(node, scans.len())?);
    }
    Ok(())
}

fn main() {
    let args = Args::parse_from(rosrust::args());
    mlmap_nodes::run_node("mlmap_play", || run(args));
}
