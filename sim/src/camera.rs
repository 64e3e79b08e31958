//! The simulated RGB-D camera: one ray per pixel, rendered colour, noisy depth,
//! exact label images and the simulated network's label images.

use mlmap_core::Transform;
use mlmap_datasets::{RgbdFrame, TruthFrame};
use rayon::prelude::*;

use super::boundary::ObservedImage;
use super::classes::SurfaceTruth;
use super::config::CameraConfig;
use super::hash::{combine, gaussian, key, Stream};
use super::moving::MovingObject;
use super::network::{NetworkSimulator, Observation, Sensor};
use super::scene::{Hit, Scene};
use super::shading::{sky, to_rgb8, Shader};

/// Value of `truth_traversable` / `pred_traversable` where a pixel sees no surface.
pub const NO_SURFACE: u8 = 255;

/// One camera frame: what the RGB-D camera gives, with the exact truth and
/// the simulated network's output per pixel (row-major like the images).
#[derive(Clone, Debug)]
pub struct CameraFrame {
    /// Colour, noisy depth (0.0 where there is no surface within `max_depth`),
    /// intrinsics and pose; no label channels: the truth is kept below, and
    /// [`CameraFrame::with_truth`] makes it the channels.
    pub rgbd: RgbdFrame,
    /// Exact class per pixel (0 where there is no surface).
    pub truth_class: Vec<u8>,
    /// Exact traversability: 1, 0, or [`NO_SURFACE`].
    pub truth_traversable: Vec<u8>,
    /// The simulated network's class per pixel (0 where there is no surface).
    pub pred_class: Vec<u8>,
    /// The simulated network's traversability: 1, 0, or [`NO_SURFACE`].
    pub pred_traversable: Vec<u8>,
}

impl CameraFrame {
    /// The frame as an RGB-D dataset has it: the exact truth as its label
    /// channels, like the label folders `mlmap demo` writes (class 0 and
    /// traversability `NaN` where there is no surface).
    pub fn with_truth(&self) -> RgbdFrame {
        RgbdFrame {
            labels: Some(self.truth_class.iter().map(|&c| c as u32).collect()),
            traversability: Some(traversability_channel(&self.truth_traversable)),
            ..self.rgbd.clone()
        }
    }

    /// The frame for the reprojection protocol: the truth and the network's calls.
    pub fn truth_frame(&self) -> TruthFrame {
        TruthFrame { frame: self.with_truth(), segmentation: traversability_channel(&self.pred_traversable) }
    }
}

/// 1 / 0 / [`NO_SURFACE`] as a traversability channel: 1.0 / 0.0 / `NaN`.
pub(crate) fn traversability_channel(t: &[u8]) -> Vec<f32> {
    t.iter().map(|&t| if t == NO_SURFACE { f32::NAN } else { t as f32 }).collect()
}

/// What one pixel's ray found: the surface and its truth, the world direction,
/// and the cosine to the optical axis (turns ray length into depth).
struct PixelRay {
    seen: Option<(Hit, SurfaceTruth)>,
    direction: [f64; 3],
    axial: f64,
}

/// Unit direction of pixel `(u, v)` in the optical frame.
fn pixel_ray(config: &CameraConfig, u: usize, v: usize) -> [f64; 3] {
    let x = (u as f64 - config.cx) / config.fx;
    let y = (v as f64 - config.cy) / config.fy;
    let n = (x * x + y * y + 1.0).sqrt();
    [x / n, y / n, 1.0 / n]
}

/// The image from `pose`, among the scene and the frame's moving objects.
#[allow(clippy::too_many_arguments)]
pub(crate) fn render(
    scene: &Scene,
    movers: &[MovingObject],
    config: &CameraConfig,
    network: &NetworkSimulator<'_>,
    shader: &Shader,
    pose: &Transform,
    frame: usize,
    image_path: std::path::PathBuf,
) -> CameraFrame {
    let (w, h) = (config.width, config.height);
    let origin = pose.translation();
    let pixels: Vec<PixelRay> = (0..w * h)
        .into_par_iter()
        .with_min_len(64)
        .map(|i| {
            let optical = pixel_ray(config, i % w, i / w);
            let d = pose.rotate(optical);
            let hit = scene.cast_among(movers, origin, d, config.max_depth / optical[2]);
            let seen = hit.map(|hit| (hit, scene.truth_of(hit.surface, hit.point)));
            PixelRay { seen, direction: d, axial: optical[2] }
        })
        .collect();

    let mut cells = vec![None; w * h];
    let mut seen = Vec::new();
    for (i, pixel) in pixels.iter().enumerate() {
        if let Some((hit, truth)) = &pixel.seen {
            cells[i] = Some(seen.len() as u32);
            seen.push((i, *hit, *truth));
        }
    }
    let points: Vec<[f64; 3]> = seen.iter().map(|s| s.1.point).collect();
    let truths: Vec<SurfaceTruth> = seen.iter().map(|s| s.2).collect();
    let positions: Vec<(u32, u32)> = seen.iter().map(|s| ((s.0 / w) as u32, (s.0 % w) as u32)).collect();
    let width = network.config.boundary_width_m;
    let image = ObservedImage {
        rows: h,
        cols: w,
        wrap_cols: false,
        cells: &cells,
        points: &points,
        truths: &truths,
        positions: &positions,
    };
    let neighbours = image.neighbours(width, |k| {
        let t = seen[k].1.t.max(0.05);
        let rows = (width * config.fy / t).ceil().clamp(1.0, 24.0) as usize;
        let cols = (width * config.fx / t).ceil().clamp(1.0, 24.0) as usize;
        (rows, cols)
    });
    let observations: Vec<Observation> = seen
        .iter()
        .zip(&neighbours)
        .map(|((_, hit, truth), neighbour)| Observation::of(hit, *truth, *neighbour))
        .collect();
    let predictions = network.predict(&observations, frame, Sensor::Camera);

    let depth_key = key(network.seed, Stream::CameraDepth, frame as u64);
    let pixel_key = key(network.seed, Stream::CameraPixel, frame as u64);
    let mut out = CameraFrame {
        rgbd: RgbdFrame {
            width: w,
            height: h,
            rgb: vec![0; 3 * w * h],
            depth: vec![0.0; w * h],
            fx: config.fx,
            fy: config.fy,
            cx: config.cx,
            cy: config.cy,
            camera_to_world: *pose,
            labels: None,
            traversability: None,
            image_path,
        },
        truth_class: vec![0; w * h],
        truth_traversable: vec![NO_SURFACE; w * h],
        pred_class: vec![0; w * h],
        pred_traversable: vec![NO_SURFACE; w * h],
    };
    let colours: Vec<[u8; 3]> = pixels
        .par_iter()
        .enumerate()
        .map(|(i, pixel)| {
            let d = pixel.direction;
            let linear = match &pixel.seen {
                Some((hit, truth)) => shader.shade(scene, hit, truth.class, d, config.max_depth),
                None => sky(d),
            };
            to_rgb8(linear, combine(pixel_key, i as u64))
        })
        .collect();
    for (i, c) in colours.iter().enumerate() {
        out.rgbd.rgb[3 * i..3 * i + 3].copy_from_slice(c);
    }
    for ((i, hit, truth), prediction) in seen.iter().zip(&predictions) {
        let i = *i;
        let axial = hit.t * pixels[i].axial;
        let noisy = axial * (1.0 + config.depth_noise_std * gaussian(combine(depth_key, i as u64)));
        out.rgbd.depth[i] = noisy.max(1e-3) as f32;
        out.truth_class[i] = truth.class as u8;
        out.truth_traversable[i] = truth.traversable as u8;
        out.pred_class[i] = prediction.class as u8;
        out.pred_traversable[i] = prediction.traversable as u8;
    }
    out
}
