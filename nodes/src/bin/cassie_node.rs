//! `cassie_node`: MultiLayerMapping's live node for the Cassie robot.
//! Subscribes to `/labeled_pointcloud` and `/labeled_pointcloud_traversability`
//! (`sensor_msgs/PointCloud`, the label in `channels[0]`), transforms each cloud
//! into `static_frame` (default `/odom`) with TF at its stamp, and maps the
//! first into the semantic layer and the second into the traversability layer.
//! As the original, semantic labels 0, 1, 7, 8, 9, 11, 12 and 13 (free, water,
//! car, person, bike, stair, traffic sign, sky in the NCLT set) are dropped.
//!
//! The two clouds come separately, so the layers live in two maps: the
//! semantic one (`topic`, default `/semantic_map`; services `~save_map`,
//! `~reset`) and the traversability one (`/traversability_map`; services
//! `~traversability/save_map`, `~traversability/reset`).

use anyhow::anyhow;
use mlmap::config::RawConfig;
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
        let cfg = params::node_config()?;
        let mut semantic_cfg = cfg.clone();
        if !cfg.has("layers") {
            semantic_cfg.load_str("layers: [{type: semantic}]", "cassie_node semantic layer")?;
        }
        let mut trav_cfg: RawConfig = cfg.clone();
        trav_cfg.load_str(
            "layers: [{type: traversability, name: traversability, sources: [network]}]\ntopic: /traversability_map",
            "cassie_node traversability layer",
        )?;
        let (semantic, _s1) = MapServer::start(mlmap::setup::new_map(&semantic_cfg)?, &semantic_cfg, "odom")?;
        let (traversability, _s2) =
            MapServer::start_with_services(mlmap::setup::new_map(&trav_cfg)?, &trav_cfg, "odom", "~traversability/")?;
        let mut place = Placement::from_config(&cfg, "odom", Vec::new());
        place.map_frame = frame_name(cfg.str_or("static_frame", "/odom")).to_string();
        let tf = TfListener::new()?;

        let (tf1, place1) = (tf.clone(), place.clone());
        let _semantic_sub = rosrust::subscribe("/labeled_pointcloud", 10, move |cloud: PointCloud| {
            match scan_of(&cloud, &tf1, &place1) {
                Ok((mut scan, values)) => {
                    let keep: Vec<usize> =
                        (0..values.len()).filter(|&i| !DROPPED_CLASSES.contains(&(values[i] as u32))).collect();
                    scan.points = keep.iter().map(|&i| scan.points[i]).collect();
                    scan.labels = Some(keep.iter().map(|&i| values[i] as u32).collect());
                    semantic.insert(&scan, &describe(&cloud));
                }
                Err(e) => {
                    rosrust::ros_err!("{} dropped: {e:#}; the map is unchanged", describe(&cloud));
                }
            }
        })
        .map_err(|e| anyhow!("cannot subscribe to /labeled_pointcloud: {e}"))?;
        let _traversability_sub =
            rosrust::subscribe("/labeled_pointcloud_traversability", 10, move |cloud: PointCloud| {
                match scan_of(&cloud, &tf, &place) {
                    Ok((mut scan, values)) => {
                        scan.set_field(TRAVERSABILITY, Some(values));
                        traversability.insert(&scan, &describe(&cloud));
                    }
                    Err(e) => {
                        rosrust::ros_err!("{} dropped: {e:#}; the map is unchanged", describe(&cloud));
                    }
                }
            })
            .map_err(|e| anyhow!("cannot subscribe to /labeled_pointcloud_traversability: {e}"))?;
        rosrust::spin();
        Ok(())
    })
}
