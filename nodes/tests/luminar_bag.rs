//! A real LiDAR bag (Luminar: x y z at 0/4/8, intensity at 16, time and
//! laser_id fields, point_step 32) decodes to the points Debian's own
//! `sensor_msgs.point_cloud2.read_points` gives.

mod common;

use std::process::Command;

use mlmap_nodes::cloud::decode;
use mlmap_nodes::msg::sensor_msgs::PointCloud2;
use rosbag::{ChunkRecord, MessageRecord, RosBag};
use rosrust::RosMsg;

const REFERENCE: &str = r#"
import sys, rosbag
from sensor_msgs import point_cloud2 as pc2
for _, msg, _ in rosbag.Bag(sys.argv[1]).read_messages(topics=["/luminar_pointcloud"]):
    pts = list(pc2.read_points(msg, field_names=("x", "y", "z", "intensity", "laser_id")))
    print(len(pts), *["%.17g" % v for v in pts[0]], *["%.17g" % v for v in pts[-1]],
          "%.17g" % sum(p[0] + 2 * p[1] + 3 * p[2] for p in pts), sum(p[4] for p in pts))
"#;

#[test]
fn luminar_clouds_decode_like_rospy() {
    let Some(bag) = common::shared_data("rosbag/luminar_pointcloud2.bag") else {
        mlmap_core::testing::skip("luminar_clouds_decode_like_rospy: ../shared/data/rosbag is absent");
        return;
    };
    let mut ours = Vec::new();
    let mut conn = std::collections::HashMap::new();
    for rec in RosBag::new(&bag).unwrap().chunk_records() {
        let ChunkRecord::Chunk(chunk) = rec.unwrap() else { continue };
        for msg in chunk.messages() {
            match msg.unwrap() {
                MessageRecord::Connection(c) => {
                    conn.insert(c.id, c.topic.to_string());
                }
                MessageRecord::MessageData(m) if conn[&m.conn_id] == "/luminar_pointcloud" => {
                    let cloud = PointCloud2::decode(m.data).unwrap();
                    assert_eq!(cloud.point_step, 32);
                    let d = decode(&cloud, &["intensity".into(), "laser_id".into()]).unwrap();
                    let (first, last) = (d.points[0], *d.points.last().unwrap());
                    let (inten, ids) = (&d.fields["intensity"], &d.fields["laser_id"]);
                    let n = d.points.len();
                    let weighted: f64 =
                        d.points.iter().map(|p| p[0] as f64 + 2.0 * p[1] as f64 + 3.0 * p[2] as f64).sum();
                    let id_sum: f64 = ids.iter().map(|&v| v as f64).sum();
                    ours.push((n, first, inten[0], ids[0], last, inten[n - 1], ids[n - 1], weighted, id_sum));
                }
                _ => {}
            }
        }
    }
    assert_eq!(ours.len(), 5);

    let out = match Command::new("/usr/bin/python3").args(["-c", REFERENCE, bag.to_str().unwrap()]).output() {
        Ok(o) if o.status.success() => o,
        other => {
            mlmap_core::testing::skip(&format!("the rospy comparison of luminar_clouds_decode_like_rospy: {other:?}"));
            return;
        }
    };
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<Vec<f64>> =
        text.lines().map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(lines.len(), 5);
    for (o, r) in ours.iter().zip(&lines) {
        assert_eq!(o.0 as f64, r[0]);
        let firsts = [o.1[0], o.1[1], o.1[2], o.2, o.3];
        let lasts = [o.4[0], o.4[1], o.4[2], o.5, o.6];
        for (i, v) in firsts.iter().chain(&lasts).enumerate() {
            assert_eq!(*v as f64, r[1 + i], "value {i} of the first/last point");
        }
        assert!((o.7 - r[11]).abs() <= 1e-6 * r[11].abs().max(1.0), "{} vs {}", o.7, r[11]);
        assert_eq!(o.8, r[12]);
        assert!(o.0 > 30_000);
    }
}
