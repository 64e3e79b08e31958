//! `cassie_node`: MultiLayerMapping's live node for the Cassie robot.
//! Subscribes to `/labeled_pointcloud` and `/labeled_pointcloud_traversability`
//! (`sensor_msgs/PointCloud`, the label in `channels[0]`) and transforms each
//! cloud into `static_frame` (default `/odom`) with TF at its stamp. One map
//! takes both: the labelled cloud updates the semantic layer and, through the
//! coupling, `semantic_traversability` on the same cells; the traversability
//! cloud updates `traversability` and `semantic_traversability` (see
//! [`mlmap::original`]). As the original, semantic labels 0, 1, 7, 8, 9, 11,
//! 12 and 13 (free, water, car, person, bike, stair, traffic sign, sky in the
//! NCLT set) are dropped.
//!
//! Markers: `topic` (default `/semantic_map`), `/traversability_map`,
//! `/semantic_traversability_map`; services `~save_map`, `~reset`, `~stats`.

use anyhow::anyhow;
use mlmap::original::Executable;
use mlmap_core::Scan;
use mlmap_core::TRAVERSABILITY;
use mlmap_nodes::ingest::Placement;
use mlmap_nodes::msg::sensor_msgs::PointCloud;
use mlmap_nodes::server::MapServer;
use mlmap_nodes::tf::{frame_name, stamp_ns, TfListener};
use mlmap_nodes::{params, run_node};

/// Semantic classes the original leaves out of the map.
const DROPPED_CLASSES: [u32; 8] = [0, 1, 7, 8, 9, 11, 12, 13];

/// A PointCloud (v1) as a scan in the static frame: points, labels from channel 0.
fn scan_of(cloud: &PointCloud, tf: &TfListener, place: &Placement) -> anyhow::Result<(Scan, Vec<f32>)> {
    let values = cloud.channels.first().map(|c| &c.values).ok_or_else(|| anyhow!("the cloud has no channel"))?;
    if values.len() != cloud.points.len() {
        anyhow::bail!(
            "channel `{}` has {} values for {} points",
            cloud.channels[0].name,
            values.len(),
            cloud.points.len()
        );
    }
    if cloud.points.is_empty() {
        anyhow::bail!("the cloud is empty");
    }
    let frame = frame_name(&cloud.header.frame_id);
    let time = stamp_ns(cloud.header.stamp);
    let to_map = tf.lookup(&place.map_frame, frame, time, place.tf_timeout, place.tf_tolerance)?;
    let points = cloud.points.iter().map(|p| [p.x, p.y, p.z]).collect();
    Ok((Scan { points, to_map, origin: to_map.translation(), ..Default::default() }, values.clone()))
}

fn describe(cloud: &PointCloud) -> String {
    format!("cloud #{} (frame `{}`)", cloud.header.seq, cloud.header.frame_id)
}

fn main() {
    run_node("cassie_node", || {
        let mut cfg = params::node_config()?;
        if !cfg.has("topic") {
            cfg.load_str("topic: /semantic_map", "cassie_node default topic")?;
        }
        mlmap::original::apply(&mut cfg, Executable::Cassie)?;
        let (server, _services) = MapServer::start(mlmap::setup::new_map(&cfg)?, &cfg, "odom")?;
        let mut place = Placement::from_config(&cfg, "odom", Vec::new());
        place.map_frame = frame_name(cfg.str_or("static_frame", "/odom")).to_string();
        let tf = TfListener::new()?;

        let (tf1, place1, semantic) = (tf.clone(), place.clone(), server.clone());
        let _semantic_sub = rosrust::subscribe("/labeled_pointcloud", 10, move |cloud: PointCloud| {
            semantic.received();
            match scan_of(&cloud, &tf1, &place1) {
                Ok((mut scan, values)) => {
                    let keep: Vec<usize> =
                        (0..values.len()).filter(|&i| !DROPPED_CLASSES.contains(&(values[i] as u32))).collect();
                    scan.points = keep.iter().map(|&i| scan.points[i]).collect();
                    scan.labels = Some(keep.iter().map(|&i| values[i] as u32).collect());
                    semantic.insert(&scan, &describe(&cloud), cloud.header.stamp);
                }
                Err(e) => {
                    semantic.dropped(&describe(&cloud), &format!("{e:#}"));
                }
            }
        })
        .map_err(|e| anyhow!("cannot subscribe to /labeled_pointcloud: {e}"))?;
        let _traversability_sub =
            rosrust::subscribe("/labeled_pointcloud_traversability", 10, move |cloud: PointCloud| {
                server.received();
                match scan_of(&cloud, &tf, &place) {
                    Ok((mut scan, values)) => {
                        scan.set_field(TRAVERSABILITY, Some(values));
                        server.insert(&scan, &describe(&cloud), cloud.header.stamp);
                    }
                    Err(e) => {
                        server.dropped(&describe(&cloud), &format!("{e:#}"));
                    }
                }
            })
            .map_err(|e| anyhow!("cannot subscribe to /labeled_pointcloud_traversability: {e}"))?;
        rosrust::spin();
        Ok(())
    })
}
