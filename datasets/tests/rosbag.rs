//! ROS bags as datasets: LA3DM's sim_structured bag (clouds in /map, poses
//! about 40 ms later), a bag without poses, and bags written by the tests'
//! own writer (clouds read one at a time, truncation at every byte).

mod support;

use std::path::PathBuf;

use mlmap_datasets::rosbag::{BagOptions, RosBagSource};
use mlmap_datasets::ScanSource;
use support::bag_writer::BagWriter;
use support::ros_messages::{CloudMessage, CLOUD_TYPE};

fn shared(rel: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data").join(rel);
    if !p.exists() {
        mlmap_core::testing::skip(&format!("{} is absent", p.display()));
    }
    p.exists().then_some(p)
}

#[test]
fn sim_structured_bag_pairs_clouds_with_their_poses() {
    let Some(bag) = shared("la3dm-sim/sim_structured/sim_structured.bag") else { return };
    let source = RosBagSource::open(&bag, BagOptions { pose_tolerance: 0.2, ..Default::default() }).unwrap();
    assert_eq!(source.len(), 12);
    let first = source.scan(0).unwrap();
    assert_eq!(first.points.len(), 3500);
    assert!(first.to_map.is_identity(), "the clouds are already in /map");
    // The first pose of the bag: (1, 1, 0.1), as the PCD's VIEWPOINT.
    assert!((first.origin[0] - 1.0).abs() < 1e-3 && (first.origin[2] - 0.1).abs() < 1e-3, "{:?}", first.origin);
    let fourth = source.scan(3).unwrap();
    assert!((fourth.origin[0] - 4.0).abs() < 1e-3, "scan 3 takes its own pose, not the previous one");

    let strict = RosBagSource::open(&bag, BagOptions { pose_tolerance: 0.001, ..Default::default() }).unwrap();
    let e = strict.scan(0).unwrap_err().to_string();
    assert!(e.contains("no pose within 0.001 s"), "{e}");
}

#[test]
fn a_bag_without_poses_or_with_a_wrong_topic_is_a_named_error() {
    let Some(bag) = shared("rosbag/luminar_pointcloud2.bag") else { return };
    let e = RosBagSource::open(&bag, BagOptions::default()).err().unwrap().to_string();
    assert!(e.contains("geometry_msgs/PoseStamped topics"), "{e}");
    let asked = BagOptions { cloud_topic: Some("/nope".into()), ..Default::default() };
    let e = RosBagSource::open(&bag, asked).err().unwrap().to_string();
    assert!(e.contains("no topic /nope") && e.contains("/luminar_pointcloud"), "{e}");
}

/// A bag cut short (a recorder killed mid-write) at any point is an error
/// naming the file, never a panic.
#[test]
fn a_truncated_bag_is_an_error_naming_it() {
    let Some(bag) = shared("la3dm-sim/sim_structured/sim_structured.bag") else { return };
    let bytes = std::fs::read(&bag).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut errors = 0;
    for cut in [13, 100, 4096, bytes.len() / 10, bytes.len() / 2, bytes.len() * 9 / 10, bytes.len() - 1] {
        let path = dir.path().join(format!("cut_{cut}.bag"));
        std::fs::write(&path, &bytes[..cut]).unwrap();
        match RosBagSource::open(&path, BagOptions { pose_tolerance: 0.2, ..Default::default() }) {
            Err(e) => {
                let e = e.to_string();
                assert!(e.contains(&format!("cut_{cut}.bag")), "the error does not name the file: {e}");
                errors += 1;
            }
            Ok(source) => {
                // What a partial bag still holds must read cleanly.
                for i in 0..source.len() {
                    let _ = source.scan(i);
                }
            }
        }
    }
    assert!(errors >= 5, "only {errors} of 7 truncated bags were refused");
}

const SECOND: u64 = 1_000_000_000;

/// Two poses and two clouds in `map`, one chunk per message; the second
/// cloud's message is cut short when `broken`.
fn two_cloud_bag(broken: bool) -> Vec<u8> {
    let points = [[1.0, 2.0, 0.5], [1.5, 2.0, 0.5]];
    let cloud = |stamp| CloudMessage::xyz_label("map", stamp, &points, &[1, 2]);
    let mut second = cloud(2 * SECOND).to_ros();
    if broken {
        second.truncate(second.len() / 2);
    }
    BagWriter::new()
        .pose("/pose", "map", SECOND, [1.0, 2.0, 1.5], [0.0, 0.0, 0.0, 1.0])
        .pose("/pose", "map", 2 * SECOND, [1.5, 2.0, 1.5], [0.0, 0.0, 0.0, 1.0])
        .cloud("/points", &cloud(SECOND))
        .message("/points", CLOUD_TYPE, 2 * SECOND, second)
        .chunk_per_message()
        .finish()
}

/// Opening a bag reads its index and poses, not its clouds: each cloud is
/// decoded when asked for, so a bad one is named when it is read and the
/// others still map.
#[test]
fn clouds_are_decoded_when_asked_for() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("robot.bag");
    std::fs::write(&path, two_cloud_bag(true)).unwrap();
    let source = RosBagSource::open(&path, BagOptions::default()).unwrap();
    assert_eq!(source.len(), 2);
    let first = source.scan(0).unwrap();
    assert_eq!(first.points, vec![[1.0, 2.0, 0.5], [1.5, 2.0, 0.5]]);
    assert_eq!(first.labels, Some(vec![1, 2]));
    assert_eq!(first.origin, [1.0, 2.0, 1.5]);
    let e = source.scan(1).unwrap_err().to_string();
    assert!(e.contains("robot.bag") && e.contains("cloud 1 on /points"), "{e}");
    assert_eq!(source.scan(0).unwrap().points, first.points, "a cloud can be read again");
}

/// A bag cut at any byte opens with the clouds it still holds, or is an
/// error naming it; never a panic.
#[test]
fn a_bag_cut_at_any_byte_is_read_or_refused_by_name() {
    let bytes = two_cloud_bag(false);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cut.bag");
    let mut refused = 0;
    for cut in 0..bytes.len() {
        std::fs::write(&path, &bytes[..cut]).unwrap();
        match RosBagSource::open(&path, BagOptions::default()) {
            Err(e) => {
                assert!(e.to_string().contains("cut.bag"), "cut at {cut}: {e}");
                refused += 1;
            }
            Ok(source) => (0..source.len()).for_each(|i| drop(source.scan(i))),
        }
    }
    // The index is at the end: a cut before it loses every cloud.
    assert!(refused > bytes.len() / 2, "only {refused} of {} cut bags refused", bytes.len());
    std::fs::write(&path, &bytes).unwrap();
    assert_eq!(RosBagSource::open(&path, BagOptions::default()).unwrap().len(), 2);
}
