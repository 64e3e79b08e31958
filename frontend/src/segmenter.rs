//! [`Segmenter`]: the multitask segmentation network through onnxruntime.

use std::path::{Path, PathBuf};

use ndarray::{Array4, ArrayViewD, Ix4};
use ort::session::builder::GraphOptimizationLevel;
use ort::session::Session;
use ort::value::TensorRef;

use crate::runtime::{self, RuntimeError};

/// Input name of the exported graph (`N×3×H×W` RGB in `[0, 1]`).
pub const INPUT: &str = "image";
/// Output with the semantic logits (`N×C×H×W`).
pub const SEMANTIC_OUTPUT: &str = "semantic_logits";
/// Output with the traversability logits (`N×2×H×W`, class 1 = traversable;
/// a single channel is read as a sigmoid logit).
pub const TRAVERSABILITY_OUTPUT: &str = "traversability_logits";

/// Errors of [`Segmenter`]; every variant names the model file.
#[derive(Debug, thiserror::Error)]
pub enum SegmenterError {
    #[error("model `{}`: {source}", model.display())]
    Runtime { model: PathBuf, source: RuntimeError },
    #[error("model file `{}` does not exist", model.display())]
    ModelNotFound { model: PathBuf },
    #[error("model `{}`: cannot load: {message}", model.display())]
    Load { model: PathBuf, message: String },
    #[error("model `{}`: output `{name}` is missing (outputs: {available:?})", model.display())]
    MissingOutput { model: PathBuf, name: String, available: Vec<String> },
    #[error("model `{}`: input is {got} bytes, expected {expected} for {width}×{height} RGB", model.display())]
    InputSize { model: PathBuf, got: usize, expected: usize, width: usize, height: usize },
    #[error("model `{}`: inference failed: {message}", model.display())]
    Inference { model: PathBuf, message: String },
    #[error("model `{}`: output `{name}` has shape {shape:?}, expected [{batch}, C, {height}, {width}]", model.display())]
    OutputShape { model: PathBuf, name: String, shape: Vec<usize>, batch: usize, width: usize, height: usize },
    #[error("model `{}`: {classes} semantic classes do not fit in u8 labels", model.display())]
    TooManyClasses { model: PathBuf, classes: usize },
}

pub type Result<T, E = SegmenterError> = std::result::Result<T, E>;

/// Per-pixel network output for one image (row-major, `width × height`).
#[derive(Debug, Clone, PartialEq)]
pub struct Segmentation {
    pub width: usize,
    pub height: usize,
    /// Number of semantic classes `C`.
    pub num_classes: usize,
    /// Arg-max semantic class per pixel.
    pub classes: Vec<u8>,
    /// Softmax probabilities, `C × H × W` (class-major, like the network output).
    pub class_probabilities: Vec<f32>,
    /// Probability that the pixel is traversable.
    pub traversable_probability: Vec<f32>,
}

impl Segmentation {
    /// Probability of `class` at pixel `(u, v)`.
    pub fn probability(&self, class: usize, u: usize, v: usize) -> f32 {
        self.class_probabilities[(class * self.height + v) * self.width + u]
    }

    /// Probability of the arg-max class at pixel index `i = v · width + u`.
    pub fn confidence(&self, i: usize) -> f32 {
        self.class_probabilities[self.classes[i] as usize * self.width * self.height + i]
    }
}

/// A loaded segmentation network.
pub struct Segmenter {
    session: Session,
    model: PathBuf,
}

impl std::fmt::Debug for Segmenter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Segmenter").field("model", &self.model).finish_non_exhaustive()
    }
}

impl Segmenter {
    /// Loads an ONNX model exported by `mlmap_training.export`, running with
    /// `threads` intra-op threads (0 = onnxruntime's default). The ONNX Runtime
    /// library is found with [`runtime::environment`].
    pub fn load(model: &Path, threads: usize) -> Result<Segmenter> {
        if !model.is_file() {
            return Err(SegmenterError::ModelNotFound { model: model.to_path_buf() });
        }
        let env =
            runtime::environment().map_err(|source| SegmenterError::Runtime { model: model.to_path_buf(), source })?;
        let load = |message: String| SegmenterError::Load { model: model.to_path_buf(), message };
        let mut builder = Session::builder(&env)
            .map_err(|e| load(e.to_string()))?
            .with_optimization_level(GraphOptimizationLevel::Level3)
            .map_err(|e| load(e.to_string()))?;
        if threads > 0 {
            builder = builder.with_intra_threads(threads).map_err(|e| load(e.to_string()))?;
        }
        let session = builder.commit_from_file(model).map_err(|e| load(e.to_string()))?;
        let outputs: Vec<String> = session.outputs().iter().map(|o| o.name().to_string()).collect();
        for name in [SEMANTIC_OUTPUT, TRAVERSABILITY_OUTPUT] {
            if !outputs.iter().any(|o| o == name) {
                return Err(SegmenterError::MissingOutput {
                    model: model.to_path_buf(),
                    name: name.to_string(),
                    available: outputs,
                });
            }
        }
        Ok(Segmenter { session, model: model.to_path_buf() })
    }

    /// The model file.
    pub fn model(&self) -> &Path {
        &self.model
    }

    /// Segments one `width × height` RGB image (3 bytes per pixel, row-major).
    pub fn segment(&mut self, rgb: &[u8], width: usize, height: usize) -> Result<Segmentation> {
        Ok(self.segment_batch(&[rgb], width, height)?.pop().expect("one image in, one out"))
    }

    /// Segments several `width × height` RGB images in one run of the network
    /// (a batch of `images.len()`); the results are in the same order.
    pub fn segment_batch(&mut self, images: &[&[u8]], width: usize, height: usize) -> Result<Vec<Segmentation>> {
        let expected = width * height * 3;
        for rgb in images {
            if rgb.len() != expected || width == 0 || height == 0 {
                return Err(SegmenterError::InputSize {
                    model: self.model.clone(),
                    got: rgb.len(),
                    expected,
                    width,
                    height,
                });
            }
        }
        if images.is_empty() {
            return Ok(Vec::new());
        }
        let batch = images.len();
        let input = to_nchw(images, width, height);
        let model = self.model.clone();
        let fail = |message: String| SegmenterError::Inference { model: model.clone(), message };
        let tensor = TensorRef::from_array_view(&input).map_err(|e| fail(e.to_string()))?;
        let outputs = self.session.run(ort::inputs![INPUT => tensor]).map_err(|e| fail(e.to_string()))?;
        let extract = |name: &str| -> Result<ArrayViewD<'_, f32>> {
            let value = outputs.get(name).ok_or_else(|| SegmenterError::MissingOutput {
                model: self.model.clone(),
                name: name.to_string(),
                available: outputs.keys().map(str::to_string).collect(),
            })?;
            let array = value.try_extract_array::<f32>().map_err(|e| fail(e.to_string()))?;
            let shape = array.shape().to_vec();
            if shape.len() != 4 || shape[0] != batch || shape[1] == 0 || shape[2] != height || shape[3] != width {
                return Err(SegmenterError::OutputShape {
                    model: self.model.clone(),
                    name: name.to_string(),
                    shape,
                    batch,
                    width,
                    height,
                });
            }
            Ok(array)
        };
        let semantic = extract(SEMANTIC_OUTPUT)?;
        let traversability = extract(TRAVERSABILITY_OUTPUT)?;
        let num_classes = semantic.shape()[1];
        if num_classes > 256 {
            return Err(SegmenterError::TooManyClasses { model: self.model.clone(), classes: num_classes });
        }
        let semantic = semantic.into_dimensionality::<Ix4>().map_err(|e| fail(e.to_string()))?;
        let traversability = traversability.into_dimensionality::<Ix4>().map_err(|e| fail(e.to_string()))?;

        let n = width * height;
        let mut logits = vec![0f32; num_classes];
        let mut probs = vec![0f32; num_classes];
        let mut out = Vec::with_capacity(batch);
        for b in 0..batch {
            let mut classes = vec![0u8; n];
            let mut class_probabilities = vec![0f32; num_classes * n];
            let mut traversable_probability = vec![0f32; n];
            for v in 0..height {
                for u in 0..width {
                    let i = v * width + u;
                    for (c, l) in logits.iter_mut().enumerate() {
                        *l = semantic[[b, c, v, u]];
                    }
                    classes[i] = softmax(&logits, &mut probs) as u8;
                    for (c, p) in probs.iter().enumerate() {
                        class_probabilities[c * n + i] = *p;
                    }
                    traversable_probability[i] = match traversability.shape()[1] {
                        1 => sigmoid(traversability[[b, 0, v, u]]),
                        // softmax over the two classes = sigmoid of the difference
                        _ => sigmoid(traversability[[b, 1, v, u]] - traversability[[b, 0, v, u]]),
                    };
                }
            }
            out.push(Segmentation {
                width,
                height,
                num_classes,
                classes,
                class_probabilities,
                traversable_probability,
            });
        }
        Ok(out)
    }
}

/// RGB images (row-major, interleaved) → `N×3×H×W` floats in `[0, 1]`.
fn to_nchw(images: &[&[u8]], width: usize, height: usize) -> Array4<f32> {
    let mut input = Array4::<f32>::zeros((images.len(), 3, height, width));
    for (b, rgb) in images.iter().enumerate() {
        for (i, px) in rgb.chunks_exact(3).enumerate() {
            let (v, u) = (i / width, i % width);
            for c in 0..3 {
                input[[b, c, v, u]] = px[c] as f32 / 255.0;
            }
        }
    }
    input
}

/// Writes the softmax of `logits` into `out`; returns the arg-max (first on ties).
fn softmax(logits: &[f32], out: &mut [f32]) -> usize {
    let mut best = 0;
    for (c, &l) in logits.iter().enumerate() {
        if l > logits[best] {
            best = c;
        }
    }
    let max = logits[best];
    let mut sum = 0.0;
    for (o, &l) in out.iter_mut().zip(logits) {
        *o = (l - max).exp();
        sum += *o;
    }
    for o in out.iter_mut() {
        *o /= sum;
    }
    best
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn softmax_sums_to_one_and_picks_argmax() {
        let mut p = [0.0; 3];
        assert_eq!(softmax(&[0.5, 2.0, -1.0], &mut p), 1);
        assert!((p.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert!(p[1] > p[0] && p[0] > p[2]);
    }

    #[test]
    fn nchw_layout() {
        let rgb = [255u8, 0, 51, 0, 255, 0];
        let a = to_nchw(&[&rgb, &rgb], 2, 1);
        assert_eq!(a.shape(), &[2, 3, 1, 2]);
        assert_eq!(a[[1, 0, 0, 0]], 1.0);
        assert_eq!(a[[0, 0, 0, 0]], 1.0);
        assert!((a[[0, 2, 0, 0]] - 0.2).abs() < 1e-6);
        assert_eq!(a[[0, 1, 0, 1]], 1.0);
    }
}
