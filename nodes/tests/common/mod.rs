//! Helpers of the ROS integration tests: they need Debian's `roscore` running
//! at `ROS_MASTER_URI` (scripts/test.sh starts one on loopback) and skip with a
//! message when there is none.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};
use std::time::{Duration, Instant};

use mlmap_nodes::markers::Scene;
use mlmap_nodes::msg::visualization_msgs::MarkerArray;

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// Whether a master answers; prints why a test is skipped when not. The guard
/// serialises the tests of one binary (they share the master).
pub fn master_or_skip(test: &str) -> Option<MutexGuard<'static, ()>> {
    static SERIAL: Mutex<()> = Mutex::new(());
    let ok = Command::new("rosparam")
        .args(["get", "/rosdistro"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        mlmap_core::testing::skip(&format!(
            "{test}: no ROS master at {} (scripts/test.sh starts roscore; scripts/setup.sh installs ROS)",
            std::env::var("ROS_MASTER_URI").unwrap_or_else(|_| "ROS_MASTER_URI (unset)".into())
        ));
        return None;
    }
    static INIT: OnceLock<()> = OnceLock::new();
    INIT.get_or_init(|| rosrust::init("mlmap_tests"));
    Some(SERIAL.lock().unwrap_or_else(|e| e.into_inner()))
}

/// A child process that is interrupted (SIGINT, as roslaunch does) when
/// dropped, and killed if it has not ended in time. The wait is longer than
/// roslaunch's own escalation (15 s of SIGINT, then SIGTERM and SIGKILL): its
/// nodes run in sessions of their own, so a roslaunch killed early leaves them
/// serving stale topics to the next test, whose subscriber can then hang on one.
pub struct Proc {
    pub child: Child,
}

impl Proc {
    pub fn spawn(program: &str, args: &[&str]) -> Proc {
        let child = Command::new(program)
            .args(args)
            .current_dir(repo())
            .stdin(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {program}: {e}"));
        Proc { child }
    }

    pub fn alive(&mut self) -> bool {
        self.child.try_wait().expect("wait").is_none()
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        // Already reaped (a test killed it): its pid may belong to another process now.
        if self.child.try_wait().ok().flatten().is_some() {
            return;
        }
        let pid = self.child.id().to_string();
        let _ = Command::new("kill").args(["-INT", &pid]).status();
        let deadline = Instant::now() + Duration::from_secs(30);
        while Instant::now() < deadline {
            if self.child.try_wait().ok().flatten().is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// `roslaunch mlmap <args>` in the ROS environment of `scripts/ros-env.sh`.
pub fn launch(args: &str) -> Proc {
    Proc::spawn("bash", &["-c", &format!(". scripts/ros-env.sh; exec roslaunch mlmap {args}")])
}

/// Sets a global parameter for the life of the guard, then deletes it.
pub struct GlobalParam(&'static str);

impl GlobalParam {
    pub fn set(name: &'static str, value: &str) -> Self {
        run("rosparam", &["set", name, value]);
        GlobalParam(name)
    }
}

impl Drop for GlobalParam {
    fn drop(&mut self) {
        let _ = Command::new("rosparam").args(["delete", self.0]).stderr(Stdio::null()).status();
    }
}

pub fn run(program: &str, args: &[&str]) {
    let status = Command::new(program).args(args).current_dir(repo()).status().expect(program);
    assert!(status.success(), "{program} {args:?} failed: {status}");
}

/// Loads YAML files into a node's private namespace, as `<rosparam file=...>` does.
pub fn load_params(node: &str, files: &[&str], extra: &[(&str, &str)]) {
    let _ = Command::new("rosparam").args(["delete", node]).stderr(Stdio::null()).status();
    for f in files {
        run("rosparam", &["load", f, node]);
    }
    for (k, v) in extra {
        run("rosparam", &["set", &format!("{node}/{k}"), v]);
    }
}

/// The latest message on a topic.
pub struct Latest<T> {
    value: Arc<Mutex<Option<T>>>,
    _sub: rosrust::Subscriber,
}

impl<T: rosrust::Message> Latest<T> {
    pub fn new(topic: &str) -> Self {
        let value: Arc<Mutex<Option<T>>> = Arc::default();
        let v = value.clone();
        let sub = rosrust::subscribe(topic, 2, move |m: T| *v.lock().unwrap() = Some(m)).expect("subscribe");
        Latest { value, _sub: sub }
    }

    pub fn get(&self) -> Option<T> {
        self.value.lock().unwrap().clone()
    }
}

/// What a display subscribed to a marker topic shows: every array received, added up.
pub struct Markers {
    scene: Arc<Mutex<Scene>>,
    sub: rosrust::Subscriber,
}

impl Markers {
    pub fn new(topic: &str) -> Self {
        let scene: Arc<Mutex<Scene>> = Arc::default();
        let s = scene.clone();
        let sub = rosrust::subscribe(topic, 100, move |m: MarkerArray| s.lock().unwrap().apply(&m)).expect("subscribe");
        Markers { scene, sub }
    }

    pub fn scene(&self) -> Scene {
        self.scene.lock().unwrap().clone()
    }

    pub fn cube_count(&self) -> usize {
        self.scene.lock().unwrap().cube_count()
    }

    /// Publishers of the topic this subscriber is connected to.
    pub fn publishers(&self) -> Vec<String> {
        self.sub.publisher_uris()
    }

    /// The scene once it shows cubes (panics after `timeout`).
    pub fn wait_nonempty(&self, timeout: Duration) -> Scene {
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            if self.cube_count() > 0 {
                return self.scene();
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        panic!("no markers in {timeout:?}");
    }
}

/// Waits until the cube count of `markers` has not changed for `quiet`.
pub fn settled_count(markers: &Markers, quiet: Duration, timeout: Duration) -> usize {
    let deadline = Instant::now() + timeout;
    let mut last = (usize::MAX, Instant::now());
    while Instant::now() < deadline {
        let n = markers.cube_count();
        if n != last.0 {
            last = (n, Instant::now());
        } else if n > 0 && last.1.elapsed() >= quiet {
            return n;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    if last.0 == 0 {
        eprintln!("settled_count: no markers in {timeout:?}; connected to {:?}", markers.publishers());
    }
    last.0
}

/// Calls a `std_srvs/Trigger` service with Debian's `rosservice`; its output.
pub fn call_service(name: &str) -> String {
    let out = Command::new("rosservice").args(["call", name]).output().expect("rosservice");
    let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "rosservice call {name}: {text}");
    text
}

/// Every layer's blocks and statistics are the same, bit for bit.
pub fn assert_same_maps(a: &mlmap_core::Map, b: &mlmap_core::Map) {
    assert_eq!(a.scans(), b.scans());
    let (la, lb): (Vec<_>, Vec<_>) = (a.layers().collect(), b.layers().collect());
    assert_eq!(la.len(), lb.len());
    for ((l1, g1), (l2, g2)) in la.iter().zip(&lb) {
        assert_eq!(l1.name(), l2.name());
        let keys = g1.sorted_keys();
        assert_eq!(keys, g2.sorted_keys(), "layer {}: blocks differ", l1.name());
        for k in keys {
            let (x, y) = (g1.block(k).unwrap(), g2.block(k).unwrap());
            assert!(
                x.cells().flatten().zip(y.cells().flatten()).all(|(p, q)| p.to_bits() == q.to_bits()),
                "layer {}: block differs",
                l1.name()
            );
        }
    }
}

/// Waits until a node is registered with the master.
pub fn wait_for_node(name: &str, timeout: Duration) {
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        let out = Command::new("rosnode").arg("list").output().expect("rosnode");
        if String::from_utf8_lossy(&out.stdout).lines().any(|l| l.trim() == name) {
            return;
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    panic!("node {name} did not come up in {timeout:?}");
}

/// The offline map of a method and dataset, as `mlmap run` makes it.
pub fn offline_map(method: &str, dataset: &str) -> mlmap_core::Map {
    let root = repo();
    let cfg = mlmap::config::load(Some(&root.join(method)), Some(&root.join(dataset)), &[]).expect("config");
    let mut map = mlmap::setup::new_map(&cfg).expect("map");
    let scans = mlmap::dataset::open(&cfg).expect("dataset");
    for i in 0..scans.len() {
        map.insert(&scans.scan(i).expect("scan")).expect("insert");
    }
    map
}

pub fn shared_data(rel: &str) -> Option<PathBuf> {
    let p = repo().parent().unwrap().join("shared/data").join(rel);
    p.exists().then_some(p)
}
