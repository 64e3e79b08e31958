//! `mlmap_node`: the general mapping node. Places each cloud with TF and maps
//! it into the layers of its configuration that can use it (one map):
//! - `cloud_in`: `sensor_msgs/PointCloud2` with `x y z` and any of a `label`
//!   field, per-class `prob_<k>` fields, `traversability` and Gaussian-layer fields;
//! - `semantic_cloud_in`: the same, for a robot that sends its labelled cloud apart;
//! - `traversability_cloud_in`: a traversability cloud, its `traversability`
//!   field or else its `label` field (0/1) read as traversability.
//!
//! Publishes markers per layer and offers `~save_map`, `~reset` and `~stats`.

use mlmap_core::{CellKind, TRAVERSABILITY};
use mlmap_nodes::ingest::{describe, scan_of, Placement};
use mlmap_nodes::msg::sensor_msgs::PointCloud2;
use mlmap_nodes::{params, run_node, server::MapServer, tf::TfListener};

const TOPICS: [(&str, bool); 3] =
    [("cloud_in", false), ("semantic_cloud_in", false), ("traversability_cloud_in", true)];

fn main() {
    run_node("mlmap_node", || {
        let cfg = params::node_config()?;
        let map = mlmap::setup::new_map(&cfg)?;
        let scalar_fields = match cfg.structured::<Vec<String>>("scalar_fields")? {
            Some(f) => f,
            None => map
                .layers()
                .filter_map(|(l, _)| match l.cell_kind() {
                    CellKind::ScalarField { field } => Some(field),
                    _ => None,
                })
                .collect(),
        };
        let layers = map.layer_names().join(", ");
        let (server, _services) = MapServer::start(map, &cfg, "map")?;
        let place = Placement::from_config(&cfg, "map", scalar_fields);
        let tf = TfListener::new()?;
        let mut subscribers = Vec::new();
        for (topic, traversability) in TOPICS {
            let (server, place, tf) = (server.clone(), place.clone(), tf.clone());
            let sub = rosrust::subscribe(topic, 100, move |cloud: PointCloud2| {
                let what = describe(&cloud);
                server.received();
                match scan_of(&cloud, &tf, &place) {
                    Ok(mut scan) => {
                        if traversability && scan.field(TRAVERSABILITY).is_none() {
                            let labels = scan.labels.take().map(|l| l.into_iter().map(|c| c as f32).collect());
                            scan.set_field(TRAVERSABILITY, labels);
                        }
                        if server.insert(&scan, &what, cloud.header.stamp) {
                            rosrust::ros_debug!("{what} mapped: {} points", scan.len());
                        }
                    }
                    Err(e) => {
                        server.dropped(&what, &format!("{e:#}"));
                    }
                }
            })
            .map_err(|e| anyhow::anyhow!("cannot subscribe to {topic}: {e}"))?;
            subscribers.push(sub);
        }
        rosrust::ros_info!(
            "{}: mapping clouds from cloud_in, semantic_cloud_in and traversability_cloud_in into layers {layers}",
            rosrust::name()
        );
        rosrust::spin();
        Ok(())
    })
}
