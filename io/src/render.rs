//! Top-down PNG images of map layers and of ground truth: per ground column
//! the highest known cell (or sample) is drawn.

use std::path::Path;

use anyhow::{Context, Result};
use image::{Rgb, RgbImage};
use mlmap_core::{CellState, CellValue, Map};

/// Background of columns without a value.
const EMPTY: [u8; 3] = [40, 40, 40];

/// The pixel grid of a top-down view: one pixel per `res` metres, x right, y up.
#[derive(Clone, Copy, Debug)]
pub struct TopDown {
    pub min: [f64; 2],
    pub res: f64,
    pub width: u32,
    pub height: u32,
}

impl TopDown {
    pub fn new(min: [f64; 2], max: [f64; 2], res: f64) -> Self {
        let width = (((max[0] - min[0]) / res).ceil() as u32).clamp(1, 8192);
        let height = (((max[1] - min[1]) / res).ceil() as u32).clamp(1, 8192);
        TopDown { min, res, width, height }
    }

    fn pixel(&self, x: f64, y: f64) -> Option<(u32, u32)> {
        let px = ((x - self.min[0]) / self.res).floor();
        let py = ((y - self.min[1]) / self.res).floor();
        if px < 0.0 || py < 0.0 || px >= self.width as f64 || py >= self.height as f64 {
            return None;
        }
        Some((px as u32, self.height - 1 - py as u32))
    }

    /// Draws `(x, y, z, colour)` items, keeping the highest per pixel.
    pub fn draw(&self, items: impl Iterator<Item = ([f64; 3], [u8; 3])>) -> RgbImage {
        let mut top = vec![f64::NEG_INFINITY; (self.width * self.height) as usize];
        let mut img = RgbImage::from_pixel(self.width, self.height, Rgb(EMPTY));
        for (p, c) in items {
            if let Some((u, v)) = self.pixel(p[0], p[1]) {
                let i = (v * self.width + u) as usize;
                if p[2] > top[i] {
                    top[i] = p[2];
                    img.put_pixel(u, v, Rgb(c));
                }
            }
        }
        img
    }

    /// A layer's known cells, coloured by `colour` (cells it maps to `None` are skipped).
    pub fn layer(&self, map: &Map, layer: &str, colour: impl Fn(&CellValue) -> Option<[u8; 3]>) -> Option<RgbImage> {
        let (l, g) = map.layer(layer)?;
        let geo = map.geometry();
        let items = g.iter().flat_map(|(key, data)| {
            let b = key.coord();
            data.cells().enumerate().filter_map(move |(i, s)| {
                if l.state(Some(&s)) == CellState::Unknown {
                    return None;
                }
                Some((geo.cell_center(geo.cell_in_block(b, i)), s))
            })
        });
        Some(self.draw(items.filter_map(|(p, s)| colour(&l.value(Some(&s))).map(|c| (p, c)))))
    }
}

/// Jet colour map of `v` in [0, 1].
pub fn jet(v: f64) -> [u8; 3] {
    let v = v.clamp(0.0, 1.0) * 2.0 - 1.0;
    let f = |x: f64| ((1.5 - (x).abs()).clamp(0.0, 1.0) * 255.0) as u8;
    [f(2.0 * v - 1.0), f(2.0 * v), f(2.0 * v + 1.0)]
}

/// Red (0, untraversable) through yellow to green (1, traversable).
pub fn red_green(p: f64) -> [u8; 3] {
    let p = p.clamp(0.0, 1.0);
    [(255.0 * (1.0 - p).min(0.5) * 2.0) as u8, (255.0 * p.min(0.5) * 2.0) as u8, 30]
}

pub fn save(img: &RgbImage, path: &Path) -> Result<()> {
    save_any(img, path)
}

/// Writes any image buffer the `image` crate can encode as PNG.
pub fn save_any<P, C>(img: &image::ImageBuffer<P, C>, path: &Path) -> Result<()>
where
    P: image::PixelWithColorType,
    [P::Subpixel]: image::EncodableLayout,
    C: std::ops::Deref<Target = [P::Subpixel]>,
{
    // Encoded in memory and written atomically: a failed write keeps the old file.
    let mut png = std::io::Cursor::new(Vec::new());
    img.write_to(&mut png, image::ImageFormat::Png).with_context(|| format!("cannot encode {}", path.display()))?;
    Ok(mlmap_core::atomic::write_bytes_atomic(path, png.get_ref())?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_maps_span_their_ends() {
        assert_eq!(red_green(0.0), [255, 0, 30]);
        assert_eq!(red_green(1.0), [0, 255, 30]);
        assert_eq!(jet(0.0)[0], 0);
        assert!(jet(1.0)[0] > 100 && jet(1.0)[2] == 0);
    }

    #[test]
    fn the_highest_item_wins_a_pixel() {
        let t = TopDown::new([0.0, 0.0], [1.0, 1.0], 0.5);
        let img = t.draw(
            [([0.1, 0.1, 0.0], [1, 1, 1]), ([0.2, 0.2, 2.0], [9, 9, 9]), ([0.1, 0.2, 1.0], [5, 5, 5])].into_iter(),
        );
        assert_eq!(img.get_pixel(0, 1).0, [9, 9, 9]);
        assert_eq!(img.get_pixel(1, 0).0, EMPTY);
    }
}
