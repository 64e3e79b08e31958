//! `mlmap segment`: the segmentation network on a folder of images.
//!
//! For every `*.png` / `*.jpg` / `*.jpeg` in the folder (sorted by name) it writes
//!
//! - `OUT/<stem>_semantic.png`: the arg-max class id of every pixel as 8-bit grey;
//! - `OUT/<stem>_traversability.png`: P(traversable) as 8-bit grey,
//!   `round(255 · p)` (so a pixel is traversable, p ≥ 0.5, exactly when its
//!   value is ≥ 128; 0 and 255 are certain calls);
//! - `OUT/<stem>_overlay.png`: the image blended half and half with the label
//!   set's class colours (default: the synthetic set, whose 14 classes are the
//!   committed model's).
//!
//! A model with more classes than the label set, an unreadable image or an
//! empty folder is an error naming the file.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, bail, Context, Result};
use image::{GrayImage, RgbImage};
use mlmap_datasets::LabelSet;
use mlmap_frontend::{Segmentation, Segmenter};
use serde_json::{json, Value};

use crate::progress;
use mlmap::{config::RawConfig, dataset};
use mlmap_io::render;

/// File name extensions `mlmap segment` reads (case-insensitive).
pub const EXTENSIONS: [&str; 3] = ["png", "jpg", "jpeg"];

/// The images of `dir`, sorted by file name.
pub fn list_images(dir: &Path) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(dir).with_context(|| format!("cannot read the image folder {}", dir.display()))?;
    let mut images = Vec::new();
    for entry in entries {
        let path = entry.with_context(|| format!("cannot read the image folder {}", dir.display()))?.path();
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        if path.is_file() && ext.is_some_and(|e| EXTENSIONS.contains(&e.as_str())) {
            images.push(path);
        }
    }
    images.sort();
    if images.is_empty() {
        bail!("no PNG or JPG images in {}", dir.display());
    }
    Ok(images)
}

/// Reads an image as RGB.
pub fn read_rgb(path: &Path) -> Result<RgbImage> {
    let image = image::ImageReader::open(path)
        .and_then(|r| r.with_guessed_format())
        .with_context(|| format!("cannot read image {}", path.display()))?
        .decode()
        .with_context(|| format!("cannot decode image {}", path.display()))?;
    Ok(image.to_rgb8())
}

/// P(traversable) as grey: `round(255 · p)`.
pub fn traversability_grey(p: f32) -> u8 {
    (p.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// The image blended half and half with the class colours (classes without a colour keep the image).
pub fn overlay(rgb: &RgbImage, segmentation: &Segmentation, set: &LabelSet) -> RgbImage {
    let mut out = rgb.clone();
    for (i, px) in out.pixels_mut().enumerate() {
        if let Some(c) = set.color(segmentation.classes[i] as u32) {
            for (v, c) in px.0.iter_mut().zip(c) {
                *v = (*v as u16 + c as u16).div_ceil(2) as u8;
            }
        }
    }
    out
}

/// Writes the three PNGs of one segmented image; returns its stem.
fn write_outputs(path: &Path, rgb: &RgbImage, seg: &Segmentation, out: &Path, set: &LabelSet) -> Result<String> {
    let (w, h) = (rgb.width(), rgb.height());
    let stem = path.file_stem().and_then(|s| s.to_str()).ok_or_else(|| anyhow!("{}: bad file name", path.display()))?;
    let grey = |v: Vec<u8>| GrayImage::from_raw(w, h, v).expect("segmentation size");
    render::save_any(&grey(seg.classes.clone()), &out.join(format!("{stem}_semantic.png")))?;
    let trav = seg.traversable_probability.iter().map(|&p| traversability_grey(p)).collect();
    render::save_any(&grey(trav), &out.join(format!("{stem}_traversability.png")))?;
    render::save(&overlay(rgb, seg, set), &out.join(format!("{stem}_overlay.png")))?;
    Ok(stem.to_string())
}

/// Segments images of one size in one network run and writes their PNGs;
/// returns (stem, segmentation, ms per image) for each.
fn segment_group(
    segmenter: &mut Segmenter,
    group: &[(PathBuf, RgbImage)],
    out: &Path,
    set: &LabelSet,
) -> Result<Vec<(String, Segmentation, f64)>> {
    let (w, h) = (group[0].1.width() as usize, group[0].1.height() as usize);
    let inputs: Vec<&[u8]> = group.iter().map(|(_, rgb)| rgb.as_raw().as_slice()).collect();
    let t = Instant::now();
    let names = || group.iter().map(|(p, _)| p.display().to_string()).collect::<Vec<_>>().join(", ");
    let segs = segmenter.segment_batch(&inputs, w, h).with_context(names)?;
    let ms = t.elapsed().as_secs_f64() * 1e3 / group.len() as f64;
    let mut done = Vec::with_capacity(group.len());
    for ((path, rgb), seg) in group.iter().zip(segs) {
        if seg.num_classes > set.num_classes() as usize {
            bail!(
                "{}: the model {} has {} semantic classes, more than the {} of label set `{}` (choose another with --label-set)",
                path.display(),
                segmenter.model().display(),
                seg.num_classes,
                set.num_classes(),
                set.name
            );
        }
        done.push((write_outputs(path, rgb, &seg, out, set)?, seg, ms));
    }
    Ok(done)
}

/// Runs `mlmap segment`; returns the JSON summary and the human-readable report.
pub fn run_cli(
    model: &Path,
    images: &Path,
    out: &Path,
    threads: usize,
    batch: usize,
    label_set: Option<&str>,
) -> Result<(Value, String)> {
    let files = list_images(images)?;
    let set = dataset::label_set_named(&RawConfig::default(), label_set.unwrap_or("synthetic"))?;
    let mut segmenter = Segmenter::load(model, threads).context("cannot load the segmentation network")?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let started = Instant::now();
    let bar = progress::bar(files.len() as u64, "segmenting");
    let mut histogram = vec![0u64; set.num_classes() as usize];
    let (mut ms, mut traversable, mut pixels, mut stems) = (Vec::new(), 0u64, 0u64, Vec::new());
    // Batches of up to `batch` consecutive images, split where the size changes.
    for chunk in files.chunks(batch.max(1)) {
        let mut images: Vec<(PathBuf, RgbImage)> = Vec::with_capacity(chunk.len());
        for path in chunk {
            images.push((path.clone(), read_rgb(path)?));
        }
        for group in images.chunk_by(|a, b| a.1.dimensions() == b.1.dimensions()) {
            for (stem, seg, t) in segment_group(&mut segmenter, group, out, &set)? {
                for &c in &seg.classes {
                    histogram[c as usize] += 1;
                }
                traversable += seg.traversable_probability.iter().filter(|&&p| p >= 0.5).count() as u64;
                pixels += seg.classes.len() as u64;
                ms.push(t);
                stems.push(stem);
                bar.inc(1);
            }
        }
    }
    bar.finish_and_clear();
    let mean_ms = ms.iter().sum::<f64>() / ms.len() as f64;
    let classes: Vec<Value> = histogram
        .iter()
        .enumerate()
        .filter(|(_, &n)| n > 0)
        .map(|(c, &n)| json!({ "class": c, "name": set.name(c as u32).unwrap_or(""), "pixels": n }))
        .collect();
    let v = json!({
        "model": model,
        "label_set": set.name,
        "images": files.len(),
        "stems": stems,
        "pixels": pixels,
        "classes": classes,
        "traversable_share": traversable as f64 / pixels.max(1) as f64,
        "ms_per_image": mean_ms,
        "ms_per_image_max": ms.iter().cloned().fold(0.0, f64::max),
        "seconds": started.elapsed().as_secs_f64(),
        "out": out,
    });
    let mut human = format!("{} images, {} pixels, label set {}\n", files.len(), pixels, set.name);
    for c in &classes {
        let n = c["pixels"].as_u64().unwrap_or(0);
        human.push_str(&format!(
            "{:>3} {:<16} {:>6.2} %\n",
            c["class"].as_u64().unwrap_or(0),
            c["name"].as_str().unwrap_or(""),
            100.0 * n as f64 / pixels.max(1) as f64
        ));
    }
    human.push_str(&format!(
        "traversable {:.2} %; network {mean_ms:.1} ms per image; written to {}\n",
        100.0 * traversable as f64 / pixels.max(1) as f64,
        out.display()
    ));
    Ok((v, human))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn traversability_grey_thresholds_at_128() {
        assert_eq!(traversability_grey(0.0), 0);
        assert_eq!(traversability_grey(1.0), 255);
        assert!(traversability_grey(0.5) >= 128);
        assert!(traversability_grey(0.498) < 128);
    }

    #[test]
    fn listing_sorts_filters_and_rejects_empty_folders() {
        let d = tempfile::tempdir().unwrap();
        assert!(list_images(d.path()).unwrap_err().to_string().contains("no PNG or JPG images"));
        for n in ["b.png", "a.JPG", "c.txt", "d.jpeg"] {
            std::fs::write(d.path().join(n), b"x").unwrap();
        }
        let names: Vec<String> = list_images(d.path())
            .unwrap()
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["a.JPG", "b.png", "d.jpeg"]);
        let e = read_rgb(&d.path().join("b.png")).unwrap_err();
        assert!(format!("{e:#}").contains("b.png"), "{e:#}");
        assert!(list_images(&d.path().join("nope")).unwrap_err().to_string().contains("nope"));
    }
}
