//! `mlmap_node`: the general mapping node. Subscribes to `cloud_in`
//! (`sensor_msgs/PointCloud2` with `x y z` and a `label` field, per-class
//! `prob_<k>` fields, `traversability` and Gaussian-layer fields), places each
//! cloud with TF and maps it into the layers of its configuration; publishes
//! markers per layer and offers `~save_map` and `~reset`.

use mlmap_core::CellKind;
use mlmap_nodes::ingest::{describe, scan_of, Placement};
use mlmap_nodes::msg::sensor_msgs::PointCloud2;
use mlmap_nodes::{params, run_node, server::MapServer, tf::TfListener};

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
        let _sub = rosrust::subscribe("cloud_in", 100, move |cloud: PointCloud2| {
            rosrust::ros_debug!("{} received", describe(&cloud));
            match scan_of(&cloud, &tf, &place) {
                Ok(scan) => {
                    let start = std::time::Instant::now();
                    if server.insert(&scan, &describe(&cloud)) {
                        let ms = start.elapsed().as_secs_f64() * 1e3;
                        rosrust::ros_info!("{} mapped: {} points in {ms:.0} ms", describe(&cloud), scan.len());
                    }
                }
                Err(e) => {
                    rosrust::ros_err!("{} dropped: {e:#}; the map is unchanged", describe(&cloud));
                }
            }
        })
        .map_err(|e| anyhow::anyhow!("cannot subscribe to cloud_in: {e}"))?;
        rosrust::ros_info!("{}: mapping clouds from cloud_in into layers {layers}", rosrust::name());
        rosrust::spin();
        Ok(())
    })
}
