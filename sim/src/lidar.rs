//! The simulated spinning LiDAR: one ray per (beam, azimuth step), cast against
//! the scene, with Gaussian range noise and the simulated network's labels.

use mlmap_core::TRAVERSABILITY;

use mlmap_core::{Scan, Transform};
use rayon::prelude::*;

use super::boundary::ObservedImage;
use super::classes::SurfaceTruth;
use super::config::LidarConfig;
use super::hash::{combine, gaussian, key, Stream};
use super::moving::MovingObject;
use super::network::{NetworkSimulator, Observation, Sensor};
use super::scene::{Scene, SurfaceRef};

/// One LiDAR sweep with its ground truth.
#[derive(Clone, Debug)]
pub struct LidarFrame {
    /// Returns in the sensor frame (x forward, y left, z up), ordered beam by
    /// beam from the lowest, each beam by azimuth counter-clockwise from x;
    /// `to_map` is the sensor pose. `labels`: the simulated network's class per
    /// point; `traversability`: its 0.0/1.0 prediction; `fields["friction"]`:
    /// the noisy friction measurement (NaN on materials without friction).
    pub scan: Scan,
    /// Exact truth of the surface each return came from, parallel to the points.
    pub truth: Vec<SurfaceTruth>,
    /// The noiseless surface points in the world (map) frame, parallel to the points.
    pub surface_points: Vec<[f64; 3]>,
    /// Whether each return came from a moving object (all false without any),
    /// parallel to the points.
    pub on_moving_object: Vec<bool>,
}

/// Unit ray directions in the sensor frame, beam-major.
fn ray_directions(config: &LidarConfig) -> Vec<[f64; 3]> {
    let beams = config.beams;
    (0..beams)
        .flat_map(|b| {
            let elevation = if beams > 1 {
                config.fov_down_deg + (config.fov_up_deg - config.fov_down_deg) * b as f64 / (beams - 1) as f64
            } else {
                0.5 * (config.fov_down_deg + config.fov_up_deg)
            }
            .to_radians();
            (0..config.azimuth_steps).map(move |a| {
                let azimuth = std::f64::consts::TAU * a as f64 / config.azimuth_steps as f64;
                [elevation.cos() * azimuth.cos(), elevation.cos() * azimuth.sin(), elevation.sin()]
            })
        })
        .collect()
}

/// The sweep from `pose`, among the scene and the frame's moving objects.
pub(crate) fn render(
    scene: &Scene,
    movers: &[MovingObject],
    config: &LidarConfig,
    network: &NetworkSimulator<'_>,
    pose: &Transform,
    frame: usize,
) -> LidarFrame {
    let directions = ray_directions(config);
    let origin = pose.translation();
    let hits: Vec<_> = directions
        .par_iter()
        .with_min_len(64)
        .map(|&d| scene.cast_among(movers, origin, pose.rotate(d), config.max_range))
        .collect();

    let mut cells = vec![None; hits.len()];
    let mut returns = Vec::new();
    for (ray, hit) in hits.iter().enumerate() {
        if let Some(hit) = hit {
            cells[ray] = Some(returns.len() as u32);
            returns.push((ray, *hit));
        }
    }
    let truth: Vec<SurfaceTruth> = returns.par_iter().map(|(_, h)| scene.truth_of(h.surface, h.point)).collect();
    let surface_points: Vec<[f64; 3]> = returns.iter().map(|(_, h)| h.point).collect();
    let on_moving_object = returns.iter().map(|(_, h)| matches!(h.surface, SurfaceRef::Moving { .. })).collect();
    let positions: Vec<(u32, u32)> = returns
        .iter()
        .map(|(ray, _)| ((ray / config.azimuth_steps) as u32, (ray % config.azimuth_steps) as u32))
        .collect();

    // Angular spacing of neighbouring rays, to turn the boundary width into pixels.
    let azimuth_step = std::f64::consts::TAU / config.azimuth_steps as f64;
    let beam_step = if config.beams > 1 {
        (config.fov_up_deg - config.fov_down_deg).to_radians() / (config.beams - 1) as f64
    } else {
        1.0
    };
    let width = network.config.boundary_width_m;
    let image = ObservedImage {
        rows: config.beams,
        cols: config.azimuth_steps,
        wrap_cols: true,
        cells: &cells,
        points: &surface_points,
        truths: &truth,
        positions: &positions,
    };
    let neighbours = image.neighbours(width, |i| {
        let r = returns[i].1.t.max(0.1);
        let rows = (width / (r * beam_step)).ceil().clamp(1.0, 3.0) as usize;
        let cols = (width / (r * azimuth_step)).ceil().clamp(1.0, 12.0) as usize;
        (rows, cols)
    });
    let observations: Vec<Observation> = returns
        .iter()
        .zip(&truth)
        .zip(&neighbours)
        .map(|(((_, hit), truth), neighbour)| Observation::of(hit, *truth, *neighbour))
        .collect();
    let predictions = network.predict(&observations, frame, Sensor::Lidar);

    let noise_key = key(network.seed, Stream::LidarRange, frame as u64);
    let points: Vec<[f32; 3]> = returns
        .par_iter()
        .map(|&(ray, hit)| {
            let range = (hit.t + config.range_noise_std * gaussian(combine(noise_key, ray as u64))).max(0.01);
            let d = directions[ray];
            [(d[0] * range) as f32, (d[1] * range) as f32, (d[2] * range) as f32]
        })
        .collect();
    let mut scan = Scan::in_sensor_frame(points, *pose);
    scan.labels = Some(predictions.iter().map(|p| p.class).collect());
    scan.set_field(TRAVERSABILITY, Some(predictions.iter().map(|p| if p.traversable { 1.0 } else { 0.0 }).collect()));
    scan.set_field("friction", Some(predictions.iter().map(|p| p.friction).collect()));
    LidarFrame { scan, truth, surface_points, on_moving_object }
}
