//! `pose_to_tf`: rebroadcasts `geometry_msgs/PoseStamped` messages (topic
//! `pose`, remap it) as TF `header.frame_id → child_frame` (parameter
//! `~child_frame`, default `sensor`), stamped as the pose. The launch files
//! use it to give the nodes TF from a bag's poses.

use anyhow::anyhow;
use mlmap_nodes::msg::geometry_msgs::{PoseStamped, TransformStamped};
use mlmap_nodes::msg::tf2_msgs::TFMessage;
use mlmap_nodes::run_node;

fn main() {
    run_node("pose_to_tf", || {
        let child: String =
            rosrust::param("~child_frame").and_then(|p| p.get().ok()).unwrap_or_else(|| "sensor".to_string());
        let tf = rosrust::publish::<TFMessage>("/tf", 100).map_err(|e| anyhow!("advertise /tf: {e}"))?;
        let _sub = rosrust::subscribe("pose", 100, move |pose: PoseStamped| {
            let mut t = TransformStamped { header: pose.header, child_frame_id: child.clone(), ..Default::default() };
            let (p, q) = (pose.pose.position, pose.pose.orientation);
            (t.transform.translation.x, t.transform.translation.y, t.transform.translation.z) = (p.x, p.y, p.z);
            t.transform.rotation = q;
            if let Err(e) = tf.send(TFMessage { transforms: vec![t] }) {
                rosrust::ros_err!("cannot publish /tf: {e}");
            }
        })
        .map_err(|e| anyhow!("cannot subscribe to pose: {e}"))?;
        rosrust::spin();
        Ok(())
    })
}
