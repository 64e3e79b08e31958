//! PNG pictures of the grids and label images.
//!
//! Grid images are drawn as seen from above with the map's +y up: pixel
//! column `ix` is cell column `ix`, pixel row 0 is the grid's last (largest y)
//! row. Unknown cells are mid grey.

use std::path::Path;

use image::{GrayImage, Rgb, RgbImage};

use crate::error::{require_len, LabelingError, Result};
use crate::grid::GridLayer;

/// Colour of unknown cells.
pub const UNKNOWN_GREY: Rgb<u8> = Rgb([128, 128, 128]);

/// Blue → cyan → green → yellow → red, evenly spaced.
const ELEVATION_STOPS: [[f32; 3]; 5] =
    [[0.0, 0.0, 255.0], [0.0, 255.0, 255.0], [0.0, 255.0, 0.0], [255.0, 255.0, 0.0], [255.0, 0.0, 0.0]];

/// Colour of `t ∈ [0, 1]` on the elevation ramp (values outside are clamped).
pub fn elevation_colour(t: f32) -> Rgb<u8> {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let segments = (ELEVATION_STOPS.len() - 1) as f32;
    let position = t * segments;
    let k = (position.floor() as usize).min(ELEVATION_STOPS.len() - 2);
    let f = position - k as f32;
    let (a, b) = (ELEVATION_STOPS[k], ELEVATION_STOPS[k + 1]);
    Rgb([0, 1, 2].map(|c| (a[c] + f * (b[c] - a[c])).round() as u8))
}

/// Red (0, untraversable) → green (1, traversable).
pub fn traversability_colour(score: f32) -> Rgb<u8> {
    let t = score.clamp(0.0, 1.0);
    Rgb([(255.0 * (1.0 - t)).round() as u8, (255.0 * t).round() as u8, 0])
}

/// Elevation picture; `range` = heights mapped to the ends of the ramp
/// (`None`: the known minimum and maximum).
pub fn elevation_image(elevation: &GridLayer, range: Option<(f32, f32)>) -> RgbImage {
    let (lo, hi) = range.unwrap_or_else(|| known_range(elevation));
    let span = if hi > lo { hi - lo } else { 1.0 };
    grid_image(elevation, |h| elevation_colour((h - lo) / span))
}

/// Traversability picture: red → green, unknown grey.
pub fn traversability_image(traversability: &GridLayer) -> RgbImage {
    grid_image(traversability, traversability_colour)
}

/// A label image (0/1/255) as an 8-bit grey PNG-ready image, values unchanged.
pub fn label_image(width: u32, height: u32, labels: &[u8]) -> Result<GrayImage> {
    require_len("label image pixels", width as usize * height as usize, labels.len())?;
    GrayImage::from_raw(width, height, labels.to_vec()).ok_or(LabelingError::SizeMismatch {
        what: "label image pixels",
        expected: width as usize * height as usize,
        actual: labels.len(),
    })
}

/// A label image coloured for viewing: green traversable, red untraversable, black unknown.
pub fn label_overlay_image(width: u32, height: u32, labels: &[u8]) -> Result<RgbImage> {
    require_len("label image pixels", width as usize * height as usize, labels.len())?;
    Ok(RgbImage::from_fn(width, height, |u, v| match labels[(v * width + u) as usize] {
        1 => Rgb([0, 255, 0]),
        0 => Rgb([255, 0, 0]),
        _ => Rgb([0, 0, 0]),
    }))
}

/// Writes an image as PNG.
pub fn save_png<P, C>(image: &image::ImageBuffer<P, C>, path: impl AsRef<Path>) -> Result<()>
where
    P: image::PixelWithColorType,
    [P::Subpixel]: image::EncodableLayout,
    C: std::ops::Deref<Target = [P::Subpixel]>,
{
    let path = path.as_ref();
    // Encoded in memory and written atomically: a failed write keeps the old file.
    let mut png = std::io::Cursor::new(Vec::new());
    image
        .write_to(&mut png, image::ImageFormat::Png)
        .map_err(|source| LabelingError::Image { path: path.to_path_buf(), source })?;
    mlmap_core::atomic::write_bytes_atomic(path, png.get_ref())
        .map_err(|source| LabelingError::Image { path: path.to_path_buf(), source: image::ImageError::IoError(source) })
}

fn known_range(layer: &GridLayer) -> (f32, f32) {
    let (lo, hi) = layer
        .values()
        .iter()
        .filter(|v| v.is_finite())
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    if lo <= hi {
        (lo, hi)
    } else {
        (0.0, 1.0)
    }
}

fn grid_image(layer: &GridLayer, colour: impl Fn(f32) -> Rgb<u8>) -> RgbImage {
    let [nx, ny] = layer.geometry().size();
    let values = layer.values();
    RgbImage::from_fn(nx as u32, ny as u32, |col, row| {
        let iy = ny - 1 - row as usize;
        let v = values[iy * nx + col as usize];
        if v.is_finite() {
            colour(v)
        } else {
            UNKNOWN_GREY
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::GridGeometry;

    #[test]
    fn ramp_ends_and_grid_orientation() {
        assert_eq!(elevation_colour(0.0), Rgb([0, 0, 255]));
        assert_eq!(elevation_colour(1.0), Rgb([255, 0, 0]));
        assert_eq!(traversability_colour(1.0), Rgb([0, 255, 0]));
        let g = GridGeometry::new([0.0, 0.0], 1.0, [2, 2]).unwrap();
        let layer = GridLayer::from_values(g, vec![0.0, f32::NAN, 1.0, 1.0]).unwrap();
        let img = traversability_image(&layer);
        // Row 0 of the picture is the grid's top row (iy = 1).
        assert_eq!(*img.get_pixel(0, 0), Rgb([0, 255, 0]));
        assert_eq!(*img.get_pixel(0, 1), Rgb([255, 0, 0]));
        assert_eq!(*img.get_pixel(1, 1), UNKNOWN_GREY);
    }
}
