//! RGB-D frames: the one frame type of the camera readers (and of the
//! simulator's camera), its assembly from a reader's files, and the one rule
//! that turns a frame into a scan.

use std::path::{Path, PathBuf};

use mlmap_core::{Scan, Transform, TRAVERSABILITY};

use crate::error::DatasetError;
use crate::tartanair::npy::{read_npy_f32, read_npy_u32};

/// Depth at or below this (metres) is no measurement in MultiLayerMapping's
/// 16-bit depth PNGs (its KITTI and TartanAir loaders keep `depth > 0.1`).
pub const MIN_DEPTH: f32 = 0.1;

/// An 8-bit RGB image, row-major, 3 bytes (R, G, B) per pixel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RgbImage {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<u8>,
}

/// One frame of an RGB-D camera: the image, its depth, the pinhole
/// intrinsics, the pose and the per-pixel label channels the dataset has.
/// Images are row-major, `width × height`; pixel `(u, v)` looks along
/// `((u - cx)/fx, (v - cy)/fy, 1)` in the optical frame (x right, y down, z forward).
#[derive(Clone, Debug)]
pub struct RgbdFrame {
    pub width: usize,
    pub height: usize,
    /// 3 bytes (R, G, B) per pixel.
    pub rgb: Vec<u8>,
    /// Depth along the optical axis in metres; 0 where invalid.
    pub depth: Vec<f32>,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    /// Optical frame → map frame.
    pub camera_to_world: Transform,
    /// Class id per pixel (0 = unlabelled), when the dataset has a label folder.
    pub labels: Option<Vec<u32>>,
    /// Traversability per pixel (0, 1, `NaN` = unknown), when the dataset has one.
    pub traversability: Option<Vec<f32>>,
    /// The RGB file, or what else the frame came from (for messages).
    pub image_path: PathBuf,
}

impl RgbdFrame {
    /// Indices `v · width + u` of the pixels a scan keeps: every `stride`-th row and
    /// column, depth in `(0, max_depth]`, in row-major order: the order of the
    /// scan's points, and of `mlmap-frontend`'s back-projection of the same depth
    /// image with the deeper pixels zeroed.
    pub fn valid_pixels(&self, max_depth: f32, stride: usize) -> Vec<usize> {
        let mut pixels = Vec::new();
        for v in (0..self.height).step_by(stride.max(1)) {
            for u in (0..self.width).step_by(stride.max(1)) {
                let d = self.depth[v * self.width + u];
                if d > 0.0 && d <= max_depth {
                    pixels.push(v * self.width + u);
                }
            }
        }
        pixels
    }

    /// The scan of the frame: the [`valid_pixels`](Self::valid_pixels) in the
    /// optical frame (`to_map` = the pose, so the origin is the camera centre),
    /// with the frame's label channels at those pixels.
    pub fn scan(&self, max_depth: f32, stride: usize) -> Scan {
        let pixels = self.valid_pixels(max_depth, stride);
        let w = self.width;
        let points = pixels
            .iter()
            .map(|&p| optical_point(p % w, p / w, self.depth[p], self.fx, self.fy, self.cx, self.cy))
            .collect();
        let mut scan = Scan::in_sensor_frame(points, self.camera_to_world);
        scan.labels = self.labels.as_ref().map(|l| pixels.iter().map(|&p| l[p]).collect());
        scan.set_field(TRAVERSABILITY, self.traversability.as_ref().map(|t| pixels.iter().map(|&p| t[p]).collect()));
        scan
    }
}

/// Pixel `(u, v)` at depth `d` (along the optical axis) as a point in the optical
/// frame (x right, y down, z forward) of a pinhole camera: `((u − cx)·d/fx, (v − cy)·d/fy, d)`.
pub fn optical_point(u: usize, v: usize, d: f32, fx: f64, fy: f64, cx: f64, cy: f64) -> [f32; 3] {
    let z = d as f64;
    [((u as f64 - cx) * z / fx) as f32, ((v as f64 - cy) * z / fy) as f32, d]
}

/// A depth image file and how its values become metres.
pub(crate) enum DepthFile {
    /// float32 `.npy`, metres; non-finite or ≤ 0 is no depth.
    Npy(PathBuf),
    /// 16-bit grey PNG, metres = value / `scaling`; ≤ [`MIN_DEPTH`] is no depth.
    Png16 { path: PathBuf, scaling: f64 },
}

/// The files of one frame, as a reader's layout names them.
pub(crate) struct FrameFiles {
    pub image: PathBuf,
    pub depth: DepthFile,
    pub labels: Option<PathBuf>,
    pub traversability: Option<PathBuf>,
}

/// Reads a frame: depth (0 where there is none), the image (same size), the
/// label channels. Without `with_image` the image is not decoded and `rgb`
/// stays empty: a scan does not need it.
pub(crate) fn read_frame(
    files: FrameFiles,
    [fx, fy, cx, cy]: [f64; 4],
    camera_to_world: Transform,
    with_image: bool,
) -> Result<RgbdFrame, DatasetError> {
    let (width, height, depth) = match &files.depth {
        DepthFile::Npy(path) => {
            let array = read_npy_f32(path)?;
            let depth = array.data.into_iter().map(|d| if d.is_finite() && d > 0.0 { d } else { 0.0 }).collect();
            (array.width, array.height, depth)
        }
        DepthFile::Png16 { path, scaling } => read_depth_png(path, *scaling)?,
    };
    let mut rgb = Vec::new();
    if with_image {
        let image = read_rgb(&files.image)?;
        check_size(&files.image, (image.width, image.height), (width, height))?;
        rgb = image.rgb;
    }
    let labels = files.labels.map(|p| read_labels(&p, width, height)).transpose()?;
    let traversability = files.traversability.map(|p| read_traversability(&p, width, height)).transpose()?;
    Ok(RgbdFrame {
        width,
        height,
        rgb,
        depth,
        fx,
        fy,
        cx,
        cy,
        camera_to_world,
        labels,
        traversability,
        image_path: files.image,
    })
}

/// The checks a camera reader makes of its options on opening.
pub(crate) fn check_camera(dir: &Path, format: &str, intrinsics: [f64; 4], stride: usize) -> Result<(), DatasetError> {
    if stride == 0 {
        return Err(DatasetError::invalid(dir, format!("{format} stride must be at least 1")));
    }
    if !intrinsics.iter().all(|v| v.is_finite()) || intrinsics[0] <= 0.0 || intrinsics[1] <= 0.0 {
        return Err(DatasetError::invalid(dir, format!("bad {format} intrinsics {intrinsics:?}")));
    }
    Ok(())
}

/// The first of `names` in `dir/folder` for frame `i`; `None` when no folder is
/// configured or it does not exist, an error when it exists without a file for the frame.
pub(crate) fn channel_file(
    dir: &Path,
    folder: &Option<String>,
    i: usize,
    names: &[String],
) -> Result<Option<PathBuf>, DatasetError> {
    let Some(folder) = folder else { return Ok(None) };
    let folder = dir.join(folder);
    if !folder.is_dir() {
        return Ok(None);
    }
    match names.iter().map(|n| folder.join(n)).find(|p| p.is_file()) {
        Some(path) => Ok(Some(path)),
        None => Err(DatasetError::invalid(
            &folder.join(&names[0]),
            format!("no label file for frame {i} (tried {})", names.join(", ")),
        )),
    }
}

/// A label folder for [`describe`](crate::ScanSource::describe) lines.
pub(crate) fn describe_folder(dir: &Path, folder: &Option<String>) -> String {
    match folder {
        None => "none".to_string(),
        Some(f) if dir.join(f).is_dir() => format!("{f}/"),
        Some(f) => format!("{f}/ (absent)"),
    }
}

pub(crate) fn decode_png(path: &Path) -> Result<image::DynamicImage, DatasetError> {
    let bytes = crate::error::read_bytes(path)?;
    image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
        .map_err(|e| DatasetError::invalid(path, format!("cannot decode PNG: {e}")))
}

/// A 16-bit grey depth PNG as `(width, height, metres)`: value / `scaling`,
/// 0 at or below [`MIN_DEPTH`]. Any other bit depth is an error: converting
/// 8-bit depth to 16 bits would silently multiply every value by 257.
pub(crate) fn read_depth_png(path: &Path, scaling: f64) -> Result<(usize, usize, Vec<f32>), DatasetError> {
    let image::DynamicImage::ImageLuma16(image) = decode_png(path)? else {
        return Err(DatasetError::invalid(path, "depth image must be a 16-bit grayscale PNG"));
    };
    let (width, height) = (image.width() as usize, image.height() as usize);
    let metres = |v: u16| {
        let d = (v as f64 / scaling) as f32;
        if d > MIN_DEPTH {
            d
        } else {
            0.0
        }
    };
    Ok((width, height, image.into_raw().into_iter().map(metres).collect()))
}

/// An RGB image file (PNG, any colour type) as 8-bit RGB.
pub fn read_rgb(path: &Path) -> Result<RgbImage, DatasetError> {
    let image = decode_png(path)?.to_rgb8();
    let (width, height) = (image.width() as usize, image.height() as usize);
    Ok(RgbImage { width, height, rgb: image.into_raw() })
}

pub(crate) fn check_size(path: &Path, found: (usize, usize), expected: (usize, usize)) -> Result<(), DatasetError> {
    if found == expected {
        return Ok(());
    }
    Err(DatasetError::invalid(
        path,
        format!("image is {}x{}, the depth image is {}x{}", found.0, found.1, expected.0, expected.1),
    ))
}

/// Integer pixel values of a grayscale PNG (8 or 16 bit) or an integer `.npy`.
fn read_integer_image(path: &Path, width: usize, height: usize) -> Result<Vec<u32>, DatasetError> {
    if path.extension().is_some_and(|e| e == "npy") {
        let array = read_npy_u32(path)?;
        check_size(path, (array.width, array.height), (width, height))?;
        return Ok(array.data);
    }
    let image = decode_png(path)?;
    check_size(path, (image.width() as usize, image.height() as usize), (width, height))?;
    match image {
        image::DynamicImage::ImageLuma8(img) => Ok(img.into_raw().into_iter().map(u32::from).collect()),
        image::DynamicImage::ImageLuma16(img) => Ok(img.into_raw().into_iter().map(u32::from).collect()),
        other => Err(DatasetError::invalid(
            path,
            format!("label image must be 8- or 16-bit grayscale, not {:?}", other.color()),
        )),
    }
}

pub(crate) fn read_labels(path: &Path, width: usize, height: usize) -> Result<Vec<u32>, DatasetError> {
    read_integer_image(path, width, height)
}

pub(crate) fn read_traversability(path: &Path, width: usize, height: usize) -> Result<Vec<f32>, DatasetError> {
    if path.extension().is_some_and(|e| e == "npy") {
        if let Ok(array) = read_npy_f32(path) {
            check_size(path, (array.width, array.height), (width, height))?;
            return Ok(array.data.into_iter().map(|t| if (0.0..=1.0).contains(&t) { t } else { f32::NAN }).collect());
        }
    }
    let values = read_integer_image(path, width, height)?;
    Ok(values.into_iter().map(|t| if t <= 1 { t as f32 } else { f32::NAN }).collect())
}
