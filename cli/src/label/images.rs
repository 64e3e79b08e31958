//! PNG outputs of `mlmap label`: grids, overlays and error maps.

#[allow(unused_imports)]
use super::*;

pub(super) fn write_grids(trav: &TraversabilityMap, out: &Path, written: &mut Vec<String>) -> Result<()> {
    let e = "elevation.png".to_string();
    image_out::save_png(&image_out::elevation_image(&trav.elevation, None), out.join(&e))?;
    let t = "traversability.png".to_string();
    image_out::save_png(&image_out::traversability_image(&trav.traversability), out.join(&t))?;
    let b = "traversable.png".to_string();
    image_out::save_png(&image_out::traversability_image(&binary_grid(trav)), out.join(&b))?;
    written.extend([e, t, b]);
    Ok(())
}

/// The thresholded grid: 1 traversable, 0 untraversable, NaN unknown.
pub(super) fn binary_grid(trav: &TraversabilityMap) -> GridLayer {
    let values = trav
        .traversability
        .values()
        .iter()
        .map(|&s| {
            if s.is_nan() {
                f32::NAN
            } else if s as f64 > trav.threshold {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    GridLayer::from_values(*trav.geometry(), values).expect("same size")
}

/// The RGB image with the labels blended in: green traversable, red untraversable.
pub(super) fn overlay(c: &CameraFrame, labels: &[u8]) -> RgbImage {
    RgbImage::from_fn(c.rgbd.width as u32, c.rgbd.height as u32, |u, v| {
        let i = v as usize * c.rgbd.width + u as usize;
        let rgb = [c.rgbd.rgb[3 * i], c.rgbd.rgb[3 * i + 1], c.rgbd.rgb[3 * i + 2]];
        let tint = match labels[i] {
            TRAVERSABLE => Some([0u8, 255, 0]),
            UNTRAVERSABLE => Some([255, 0, 0]),
            _ => None,
        };
        match tint {
            Some(t) => Rgb([0, 1, 2].map(|k| ((rgb[k] as u16 + t[k] as u16) / 2) as u8)),
            None => Rgb(rgb),
        }
    })
}

/// Errors against the truth: correct pixels dimmed green / red, false
/// "traversable" yellow, false "untraversable" magenta, unknown label where
/// the truth is known blue, no truth black.
pub(super) fn error_image(c: &CameraFrame, labels: &[u8]) -> RgbImage {
    RgbImage::from_fn(c.rgbd.width as u32, c.rgbd.height as u32, |u, v| {
        let i = v as usize * c.rgbd.width + u as usize;
        match (labels[i], c.truth_traversable[i]) {
            (TRAVERSABLE, 1) => Rgb([0, 110, 0]),
            (UNTRAVERSABLE, 0) => Rgb([110, 0, 0]),
            (TRAVERSABLE, 0) => Rgb([255, 255, 0]),
            (UNTRAVERSABLE, 1) => Rgb([255, 0, 255]),
            (UNKNOWN, 0 | 1) => Rgb([0, 0, 160]),
            _ => Rgb([0, 0, 0]),
        }
    })
}

pub(super) fn label_layer(geometry: &GridGeometry, labels: &[u8]) -> GridLayer {
    let values = labels.iter().map(|&l| if l <= 1 { l as f32 } else { f32::NAN }).collect();
    GridLayer::from_values(*geometry, values).expect("same size")
}
