//! Pictures of the default world for people to look at: a top-down view of the
//! ground-truth classes (with the route and the frame poses), of the exact
//! traversability, and camera frames, written as PNG to the temporary folder.

use super::*;

const METRES_PER_PIXEL: f64 = 0.1;

fn write_png(name: &str, width: usize, height: usize, rgb: Vec<u8>) -> std::path::PathBuf {
    let path = std::env::temp_dir().join(name);
    let image = image::RgbImage::from_raw(width as u32, height as u32, rgb).expect("buffer matches size");
    image.save(&path).expect("PNG written");
    path
}

#[test]
fn writes_top_down_and_camera_pictures() {
    let world = SyntheticWorld::generate(&SyntheticConfig::default()).expect("default world");
    let (lo, hi) = world.extent();
    let w = ((hi[0] - lo[0]) / METRES_PER_PIXEL) as usize;
    let h = ((hi[1] - lo[1]) / METRES_PER_PIXEL) as usize;
    let mut classes = vec![0u8; 3 * w * h];
    let mut traversable = vec![0u8; 3 * w * h];
    for row in 0..h {
        for col in 0..w {
            // North up: row 0 is the largest y.
            let x = lo[0] + (col as f64 + 0.5) * METRES_PER_PIXEL;
            let y = hi[1] - (row as f64 + 0.5) * METRES_PER_PIXEL;
            let Some((_, truth)) = world.cast_ray([x, y, 60.0], [0.0, 0.0, -1.0], 100.0) else {
                continue;
            };
            let k = 3 * (row * w + col);
            classes[k..k + 3].copy_from_slice(&CLASSES[truth.class as usize].color);
            let colour = match (truth.traversable, class_is_traversable(truth.class)) {
                (true, _) => [60, 200, 60],
                (false, true) => [230, 140, 20],
                (false, false) => [200, 40, 40],
            };
            traversable[k..k + 3].copy_from_slice(&colour);
        }
    }
    let mut mark = |x: f64, y: f64, colour: [u8; 3], size: i64| {
        let col = ((x - lo[0]) / METRES_PER_PIXEL) as i64;
        let row = ((hi[1] - y) / METRES_PER_PIXEL) as i64;
        for dr in -size..=size {
            for dc in -size..=size {
                let (r, c) = (row + dr, col + dc);
                if r >= 0 && c >= 0 && (r as usize) < h && (c as usize) < w {
                    let k = 3 * (r as usize * w + c as usize);
                    classes[k..k + 3].copy_from_slice(&colour);
                }
            }
        }
    };
    for p in world.route() {
        mark(p[0], p[1], [255, 255, 255], 0);
    }
    for i in 0..world.len() {
        let t = world.pose(i).translation();
        mark(t[0], t[1], [255, 0, 0], 3);
    }
    let a = write_png("mlmap-synthetic-top-down-classes.png", w, h, classes);
    let b = write_png("mlmap-synthetic-top-down-traversability.png", w, h, traversable);
    assert!(a.exists() && b.exists());

    for i in [0, world.len() / 2, world.len() - 3] {
        let cam = world.camera(i);
        let (cw, ch) = (cam.rgbd.width, cam.rgbd.height);
        // RGB | true classes | predicted classes | predicted traversability, side by side.
        let mut strip = vec![0u8; 3 * 4 * cw * ch];
        for v in 0..ch {
            for u in 0..cw {
                let k = v * cw + u;
                let out = |panel: usize| 3 * (v * 4 * cw + panel * cw + u);
                let o = out(0);
                strip[o..o + 3].copy_from_slice(&cam.rgbd.rgb[3 * k..3 * k + 3]);
                let o = out(1);
                strip[o..o + 3].copy_from_slice(&CLASSES[cam.truth_class[k] as usize].color);
                let o = out(2);
                strip[o..o + 3].copy_from_slice(&CLASSES[cam.pred_class[k] as usize].color);
                let o = out(3);
                let t = match cam.pred_traversable[k] {
                    1 => [60, 200, 60],
                    0 => [200, 40, 40],
                    _ => [0, 0, 0],
                };
                strip[o..o + 3].copy_from_slice(&t);
            }
        }
        let path = write_png(&format!("mlmap-synthetic-camera-{i:02}.png"), 4 * cw, ch, strip);
        assert!(path.exists());
    }
}
