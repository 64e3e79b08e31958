//! Pictures people can read: a top-down image enlarged so that a cell is
//! several pixels, beside a legend (class swatches with their names, or a
//! colour bar with its numbers), above a metre scale bar.

use image::{imageops, Rgb, RgbImage};

/// Long side the map part is enlarged towards (whole pixels per cell, at most 8).
const TARGET_SIDE: u32 = 900;
const MAX_ZOOM: u32 = 8;
const BACKGROUND: [u8; 3] = [24, 24, 24];
const INK: [u8; 3] = [235, 235, 235];
/// Glyphs are 8×8 bitmaps drawn at twice their size.
const GLYPH: u32 = 16;
const LINE: u32 = 22;
const MARGIN: u32 = 12;

/// What the colours of a picture mean.
#[derive(Clone, Debug)]
pub enum Legend {
    /// One swatch per class: its name and colour.
    Classes(Vec<(String, [u8; 3])>),
    /// A colour scale from `lo` (bottom) to `hi` (top): `colour(t)`, t in [0, 1].
    Scale { title: String, lo: f64, hi: f64, colour: fn(f64) -> [u8; 3] },
}

/// How many pixels a map pixel becomes.
pub fn zoom_for(width: u32, height: u32) -> u32 {
    (TARGET_SIDE / width.max(height).max(1)).clamp(1, MAX_ZOOM)
}

/// `map` (one pixel per `metres_per_pixel`) enlarged, with `legend` on its
/// right and a scale bar below it.
pub fn figure(map: &RgbImage, metres_per_pixel: f64, legend: &Legend) -> RgbImage {
    let zoom = zoom_for(map.width(), map.height());
    let big = imageops::resize(map, map.width() * zoom, map.height() * zoom, imageops::FilterType::Nearest);
    let legend_size = legend_size(legend);
    let bar_height = 2 * MARGIN + 8 + LINE;
    let width = MARGIN + big.width() + MARGIN + legend_size.0 + MARGIN;
    let height = (MARGIN + big.height() + bar_height).max(MARGIN + legend_size.1 + MARGIN);
    let mut out = RgbImage::from_pixel(width, height, Rgb(BACKGROUND));
    imageops::replace(&mut out, &big, MARGIN as i64, MARGIN as i64);
    draw_legend(&mut out, legend, MARGIN + big.width() + MARGIN, MARGIN);
    draw_scale_bar(&mut out, metres_per_pixel / zoom as f64, big.width(), MARGIN, MARGIN + big.height() + MARGIN);
    out
}

/// The longest "nice" length (1, 2 or 5 × 10^k metres) that fits in a quarter of `width_m`.
pub fn scale_bar_metres(width_m: f64) -> f64 {
    let target = (width_m / 4.0).max(1e-6);
    let decade = 10f64.powf(target.log10().floor());
    [5.0, 2.0, 1.0].into_iter().map(|f| f * decade).find(|&l| l <= target).unwrap_or(decade)
}

fn draw_scale_bar(out: &mut RgbImage, metres_per_pixel: f64, map_width: u32, x: u32, y: u32) {
    let metres = scale_bar_metres(map_width as f64 * metres_per_pixel);
    let pixels = ((metres / metres_per_pixel).round() as u32).max(1);
    fill(out, x, y, pixels, 8, INK);
    // Ticks at both ends, so the bar reads as a length.
    fill(out, x, y - 4, 2, 12, INK);
    fill(out, x + pixels - 2, y - 4, 2, 12, INK);
    text(out, &format!("{} m", number(metres)), x + pixels + 10, y - 4, INK);
}

fn legend_size(legend: &Legend) -> (u32, u32) {
    let chars = |s: &str| s.chars().count() as u32;
    match legend {
        Legend::Classes(classes) => {
            let longest = classes.iter().map(|(n, _)| chars(n)).max().unwrap_or(0);
            (LINE + 8 + longest * GLYPH, classes.len() as u32 * LINE)
        }
        Legend::Scale { title, lo, hi, .. } => {
            let labels = [number(*lo), number(*hi), number((lo + hi) / 2.0)].map(|s| chars(&s));
            let width = (24 + 8 + labels.iter().max().unwrap_or(&0) * GLYPH).max(chars(title) * GLYPH);
            (width, scale_top(0) + SCALE_HEIGHT + GLYPH)
        }
    }
}

const SCALE_HEIGHT: u32 = 240;

/// The colour bar's first row, below its title and half a label's height.
fn scale_top(y: u32) -> u32 {
    y + LINE + GLYPH / 2
}

fn draw_legend(out: &mut RgbImage, legend: &Legend, x: u32, y: u32) {
    match legend {
        Legend::Classes(classes) => {
            for (i, (name, colour)) in classes.iter().enumerate() {
                let row = y + i as u32 * LINE;
                fill(out, x, row, LINE - 6, LINE - 6, *colour);
                text(out, name, x + LINE + 8, row, INK);
            }
        }
        Legend::Scale { title, lo, hi, colour } => {
            text(out, title, x, y, INK);
            let top = scale_top(y);
            for r in 0..SCALE_HEIGHT {
                let t = 1.0 - r as f64 / (SCALE_HEIGHT - 1) as f64;
                fill(out, x, top + r, 24, 1, colour(t));
            }
            // Each number centred on the row of its value.
            for (t, v) in [(1.0, *hi), (0.5, (lo + hi) / 2.0), (0.0, *lo)] {
                let row = top + ((1.0 - t) * (SCALE_HEIGHT - 1) as f64) as u32;
                text(out, &number(v), x + 32, row - GLYPH / 2, INK);
            }
        }
    }
}

/// A number with as many digits as it needs, at most 3 after the point.
fn number(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

fn fill(out: &mut RgbImage, x: u32, y: u32, w: u32, h: u32, colour: [u8; 3]) {
    for v in y..(y + h).min(out.height()) {
        for u in x..(x + w).min(out.width()) {
            out.put_pixel(u, v, Rgb(colour));
        }
    }
}

/// Draws ASCII `s` with its top-left corner at (x, y); other characters as '?'.
fn text(out: &mut RgbImage, s: &str, x: u32, y: u32, colour: [u8; 3]) {
    use font8x8::UnicodeFonts;
    let scale = GLYPH / 8;
    for (i, c) in s.chars().enumerate() {
        let glyph = font8x8::BASIC_FONTS.get(c).or_else(|| font8x8::BASIC_FONTS.get('?')).unwrap_or([0; 8]);
        let left = x + i as u32 * GLYPH;
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) != 0 {
                    fill(out, left + col * scale, y + row as u32 * scale, scale, scale, colour);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_maps_are_enlarged_by_whole_pixels() {
        assert_eq!(zoom_for(102, 170), 5, "the TartanAir corridor: 510 × 850");
        assert_eq!(zoom_for(2000, 10), 1);
        assert_eq!(zoom_for(3, 3), MAX_ZOOM);
    }

    #[test]
    fn scale_bars_are_one_two_or_five_times_a_power_of_ten() {
        assert_eq!(scale_bar_metres(56.0), 10.0);
        assert_eq!(scale_bar_metres(10.2), 2.0);
        assert_eq!(scale_bar_metres(3.0), 0.5);
        assert_eq!(number(0.25), "0.25");
        assert_eq!(number(10.0), "10");
    }

    #[test]
    fn a_figure_holds_the_enlarged_map_every_swatch_and_the_bar() {
        let mut map = RgbImage::from_pixel(40, 20, Rgb([1, 2, 3]));
        map.put_pixel(0, 0, Rgb([200, 0, 0]));
        let legend = Legend::Classes(vec![("road".into(), [255, 0, 255]), ("grass".into(), [0, 175, 0])]);
        let f = figure(&map, 0.5, &legend);
        let zoom = zoom_for(40, 20);
        assert_eq!(zoom, 8);
        // The map's top-left pixel became a zoom × zoom square.
        for d in 0..zoom {
            assert_eq!(f.get_pixel(MARGIN + d, MARGIN + d).0, [200, 0, 0]);
        }
        assert_eq!(f.get_pixel(MARGIN + zoom, MARGIN).0, [1, 2, 3]);
        let count = |c: [u8; 3]| f.pixels().filter(|p| p.0 == c).count();
        assert!(count([255, 0, 255]) >= 16 * 16 && count([0, 175, 0]) >= 16 * 16, "one swatch per class");
        // 40 px × 0.5 m = 20 m wide: a 5 m bar, 5 / (0.5 / 8) = 80 px long, under the map.
        let bar_row = MARGIN + 20 * zoom + MARGIN + 4;
        let ink: u32 = (0..f.width()).filter(|&u| f.get_pixel(u, bar_row).0 == INK).count() as u32;
        assert!((80..80 + 8 * GLYPH).contains(&ink), "bar and label ink on its row: {ink}");
        assert_eq!(f.get_pixel(MARGIN + 79, bar_row).0, INK);
        assert_eq!(f.get_pixel(MARGIN + 81, bar_row).0, BACKGROUND);
    }

    #[test]
    fn a_colour_scale_runs_from_its_top_to_its_bottom() {
        let legend =
            Legend::Scale { title: "P(traversable)".into(), lo: 0.0, hi: 1.0, colour: |t| [(255.0 * t) as u8, 0, 0] };
        let f = figure(&RgbImage::new(10, 10), 0.1, &legend);
        let x = MARGIN + 10 * zoom_for(10, 10) + MARGIN + 2;
        assert_eq!(f.get_pixel(x, scale_top(MARGIN)).0, [255, 0, 0], "hi at the top");
        assert_eq!(f.get_pixel(x, scale_top(MARGIN) + SCALE_HEIGHT - 1).0, [0, 0, 0], "lo at the bottom");
        assert!(f.height() >= scale_top(MARGIN) + SCALE_HEIGHT + GLYPH / 2, "the lowest number fits");
    }
}
