//! `static_tf`: publishes one fixed transform, latched on `/tf_static`, with
//! the arguments of tf's `static_transform_publisher` (Debian ships none):
//! `x y z yaw pitch roll frame_id child_frame_id [period_ms]` or
//! `x y z qx qy qz qw frame_id child_frame_id [period_ms]`. The period of the
//! tf1 form is accepted and not needed: a latched `/tf_static` reaches every
//! listener, late ones included.

use anyhow::{anyhow, bail, Context, Result};
use mlmap_nodes::msg::geometry_msgs::TransformStamped;
use mlmap_nodes::msg::tf2_msgs::TFMessage;
use mlmap_nodes::run_node;
use nalgebra::UnitQuaternion;

/// The transform the arguments describe.
fn parse(args: &[String]) -> Result<TransformStamped> {
    let numbers = args.iter().take_while(|a| a.parse::<f64>().is_ok()).count();
    let frames = &args[numbers..];
    if !(numbers == 6 || numbers == 7) || frames.len() < 2 || frames.len() > 3 {
        bail!(
            "expected `x y z yaw pitch roll frame_id child_frame_id [period_ms]` or \
             `x y z qx qy qz qw frame_id child_frame_id [period_ms]`, got {args:?}"
        );
    }
    if let Some(period) = frames.get(2) {
        period.parse::<f64>().with_context(|| format!("period `{period}` is not a number"))?;
    }
    let v: Vec<f64> = args[..numbers].iter().map(|a| a.parse().expect("counted as numbers")).collect();
    if v.iter().any(|x| !x.is_finite()) {
        bail!("the transform {v:?} is not finite");
    }
    let q = if numbers == 6 {
        UnitQuaternion::from_euler_angles(v[5], v[4], v[3])
    } else {
        let q = nalgebra::Quaternion::new(v[6], v[3], v[4], v[5]);
        if q.norm() < 1e-9 {
            bail!("the quaternion ({}, {}, {}, {}) has zero length", v[3], v[4], v[5], v[6]);
        }
        UnitQuaternion::from_quaternion(q)
    };
    let mut t = TransformStamped::default();
    t.header.frame_id = frames[0].trim_start_matches('/').to_string();
    t.child_frame_id = frames[1].trim_start_matches('/').to_string();
    (t.transform.translation.x, t.transform.translation.y, t.transform.translation.z) = (v[0], v[1], v[2]);
    (t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z, t.transform.rotation.w) =
        (q.i, q.j, q.k, q.w);
    Ok(t)
}

fn main() {
    run_node("static_tf", || {
        let args: Vec<String> = rosrust::args().into_iter().skip(1).collect();
        let mut t = parse(&args)?;
        t.header.stamp = rosrust::now();
        let mut p = rosrust::publish::<TFMessage>("/tf_static", 1).map_err(|e| anyhow!("advertise /tf_static: {e}"))?;
        p.set_latching(true);
        rosrust::ros_info!("{}: {} -> {}", rosrust::name(), t.header.frame_id, t.child_frame_id);
        p.send(TFMessage { transforms: vec![t] }).map_err(|e| anyhow!("cannot publish /tf_static: {e}"))?;
        rosrust::spin();
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn both_argument_forms() {
        let t = parse(&args("1 2 3 0 0 0 odom map 100")).unwrap();
        assert_eq!((t.header.frame_id.as_str(), t.child_frame_id.as_str()), ("odom", "map"));
        assert_eq!((t.transform.translation.z, t.transform.rotation.w), (3.0, 1.0));
        let yaw = parse(&args("0 0 0 1.5707963267948966 0 0 /base_link /velodyne")).unwrap();
        assert!((yaw.transform.rotation.z - 0.5f64.sqrt()).abs() < 1e-12);
        let q = parse(&args("0 0 0 0 0 2 0 a b")).unwrap();
        assert_eq!((q.transform.rotation.z, q.transform.rotation.w), (1.0, 0.0));
    }

    #[test]
    fn bad_arguments_say_what_is_expected() {
        for bad in ["1 2 3 odom map", "0 0 0 0 0 0 0 a b c d", "0 0 0 0 0 0 0 a b fast", "0 0 0 0 0 0 0 a"] {
            assert!(parse(&args(bad)).is_err(), "{bad}");
        }
        assert!(parse(&args("0 0 0 0 0 0 0 a b")).unwrap_err().to_string().contains("zero length"));
        assert!(parse(&args("nan 0 0 0 0 0 a b")).is_err());
    }
}
