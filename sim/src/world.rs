//! [`SyntheticWorld`]: a generated scene with its trajectory and sensors.

use mlmap_core::Transform;

use super::camera::{self, CameraFrame};
use super::classes::SurfaceTruth;
use super::config::SyntheticConfig;
use super::error::SyntheticError;
use super::layout::{self, Landmarks};
use super::lidar::{self, LidarFrame};
use super::moving::{Mover, MovingObject};
use super::network::NetworkSimulator;
use super::scene::Scene;
use super::shading::Shader;
use super::traffic::{self, Street};
use super::trajectory::{camera_mount, level_pose, sample_by_arc_length, smooth_curve};

/// A procedural outdoor scene with exact ground truth, a robot trajectory through
/// it, and simulated LiDAR, RGB-D camera and segmentation network.
///
/// Frames are rendered on demand; the same config always yields bit-identical
/// frames, whatever the number of threads.
pub struct SyntheticWorld {
    config: SyntheticConfig,
    pub(crate) scene: Scene,
    poses: Vec<Transform>,
    camera_mount: Transform,
    route: Vec<[f64; 2]>,
    landmarks: Landmarks,
    shader: Shader,
    movers: Vec<Mover>,
}

impl SyntheticWorld {
    /// Builds the scene and the trajectory (cheap: tens of milliseconds).
    pub fn generate(config: &SyntheticConfig) -> Result<SyntheticWorld, SyntheticError> {
        config.validate()?;
        let half = [config.size[0] / 2.0, config.size[1] / 2.0];
        let margin = config.lidar.max_range.max(config.camera.max_depth) + 2.0;
        let layout = layout::build(config.seed, half, margin);
        let route = smooth_curve(&layout.route, 0.1);
        let landmarks = layout.landmarks.clone();
        let extent = ([-half[0], -half[1]], half);
        let scene = Scene::new(layout, extent, margin, config.robot.clone());
        let poses: Vec<Transform> = sample_by_arc_length(&route, config.scans)
            .into_iter()
            .map(|(p, yaw)| level_pose([p[0], p[1], scene.ground_height(p[0], p[1]) + config.lidar.mount_height], yaw))
            .collect();
        let sensors: Vec<[f64; 3]> = poses.iter().map(Transform::translation).collect();
        let street = Street {
            scene: &scene,
            landmarks: &landmarks,
            sensors: &sensors,
            visible_x: [-half[0] - margin, half[0] + margin],
        };
        let movers = traffic::plan(config, &street)?;
        Ok(SyntheticWorld {
            camera_mount: camera_mount(config.camera.offset, config.camera.pitch_down_deg.to_radians()),
            config: config.clone(),
            scene,
            poses,
            route,
            landmarks,
            shader: Shader::new(config.seed),
            movers,
        })
    }

    pub fn config(&self) -> &SyntheticConfig {
        &self.config
    }

    /// Number of frames (scans) along the trajectory.
    pub fn len(&self) -> usize {
        self.poses.len()
    }

    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    /// The scene extent in the world frame, `([x_min, y_min], [x_max, y_max])`.
    pub fn extent(&self) -> ([f64; 2], [f64; 2]) {
        self.scene.extent
    }

    /// LiDAR frame (x forward, y left, z up) → world, for frame `i`.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    pub fn pose(&self, i: usize) -> Transform {
        self.check(i);
        self.poses[i]
    }

    /// Camera optical frame (x right, y down, z forward) → world, for frame `i`.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    pub fn camera_pose(&self, i: usize) -> Transform {
        self.pose(i).compose(&self.camera_mount)
    }

    /// The LiDAR sweep of frame `i` with the simulated network's predictions
    /// and the exact truth of every return.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    pub fn lidar(&self, i: usize) -> LidarFrame {
        let pose = self.pose(i);
        lidar::render(&self.scene, &self.moving_objects(i), &self.config.lidar, &self.network(), &pose, i)
    }

    /// The camera image of frame `i`: colour, depth, exact and predicted labels.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    pub fn camera(&self, i: usize) -> CameraFrame {
        let pose = self.camera_pose(i);
        // No file behind the image: messages name the world and the frame.
        let name = format!("synthetic world (seed {}), camera frame {i}", self.config.seed).into();
        let movers = self.moving_objects(i);
        camera::render(&self.scene, &movers, &self.config.camera, &self.network(), &self.shader, &pose, i, name)
    }

    /// Whether anything moves in this world (`synthetic.moving`).
    pub fn has_moving_objects(&self) -> bool {
        !self.movers.is_empty()
    }

    /// The moving objects at frame `i`, in the same order in every frame
    /// (empty in a world without). They are what the sensors of frame `i`
    /// see besides the static scene; [`SyntheticWorld::truth_at`] and
    /// [`SyntheticWorld::surface_samples`] know only the static scene.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    pub fn moving_objects(&self, i: usize) -> Vec<MovingObject> {
        self.check(i);
        let t = i as f64 * self.config.moving.frame_interval_s;
        self.movers.iter().enumerate().map(|(id, m)| m.at(t, &self.scene, id)).collect()
    }

    /// The moving object that `p` (world frame) is inside of, or on, at frame `i`.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    pub fn moving_object_at(&self, p: [f64; 3], i: usize) -> Option<MovingObject> {
        self.moving_objects(i).into_iter().find(|m| m.contains(p))
    }

    /// The truth of the visible surface nearest to `p` (world frame), if one is
    /// within `tolerance` (m).
    pub fn truth_at(&self, p: [f64; 3], tolerance: f64) -> Option<SurfaceTruth> {
        self.scene.truth_at(p, tolerance)
    }

    /// Points about `spacing` (m, > 0) apart on every visible surface inside the
    /// extent, with their truth: the voxel ground truth of the world. At 0.1 m
    /// the default world gives about 0.5 million points.
    ///
    /// # Panics
    /// If `spacing` is not a positive finite number.
    pub fn surface_samples(&self, spacing: f64) -> Vec<([f32; 3], SurfaceTruth)> {
        assert!(spacing > 0.0 && spacing.is_finite(), "surface_samples: spacing must be positive, got {spacing}");
        self.scene.surface_samples(spacing)
    }

    /// Height of the walkable ground at `(x, y)`: the terrain, or the top of a
    /// sidewalk, curb, stair tread or porch over it (obstacles ignored).
    pub fn ground_height(&self, x: f64, y: f64) -> f64 {
        self.scene.ground_height(x, y)
    }

    /// The first surface along a ray from `origin` in direction `direction`
    /// (normalised here) within `max_distance`: the hit point and its truth.
    pub fn cast_ray(
        &self,
        origin: [f64; 3],
        direction: [f64; 3],
        max_distance: f64,
    ) -> Option<([f64; 3], SurfaceTruth)> {
        let n = (direction[0].powi(2) + direction[1].powi(2) + direction[2].powi(2)).sqrt();
        if !(n > 0.0 && n.is_finite()) {
            return None;
        }
        let d = direction.map(|v| v / n);
        let hit = self.scene.cast(origin, d, max_distance)?;
        Some((hit.point, self.scene.truth_of(hit.surface, hit.point)))
    }

    /// The robot's route on the ground plane (dense polyline, 0.1 m steps).
    pub fn route(&self) -> &[[f64; 2]] {
        &self.route
    }

    /// Where the wall, stairs, slopes and mud patches of this world are.
    pub fn landmarks(&self) -> &Landmarks {
        &self.landmarks
    }

    fn network(&self) -> NetworkSimulator<'_> {
        NetworkSimulator { config: &self.config.network, seed: self.config.seed }
    }

    fn check(&self, i: usize) {
        assert!(i < self.len(), "synthetic world: no frame {i} (it has {})", self.len());
    }
}

impl std::fmt::Debug for SyntheticWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SyntheticWorld")
            .field("seed", &self.config.seed)
            .field("size", &self.config.size)
            .field("frames", &self.len())
            .field("solids", &self.scene.primitives.len())
            .field("moving_objects", &self.movers.len())
            .finish()
    }
}
