//! The committed model through ort gives the same labels as onnxruntime in Python.

mod common;

use std::process::Command;

use mlmap_frontend::Segmenter;

/// Crops a `w × h` window at `(u0, v0)` out of an RGB image of width `width`.
fn crop(rgb: &[u8], width: usize, u0: usize, v0: usize, w: usize, h: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(w * h * 3);
    for v in v0..v0 + h {
        out.extend_from_slice(&rgb[(v * width + u0) * 3..(v * width + u0 + w) * 3]);
    }
    out
}

const SCRIPT: &str = r#"
import sys
import numpy as np
import onnxruntime as ort
model, image, w, h, labels_out, trav_out = sys.argv[1:7]
w, h = int(w), int(h)
rgb = np.fromfile(image, dtype=np.uint8).reshape(h, w, 3)
x = (rgb.astype(np.float32) / 255.0).transpose(2, 0, 1)[None]
opts = ort.SessionOptions()
opts.intra_op_num_threads = 1
sess = ort.InferenceSession(model, opts, providers=["CPUExecutionProvider"])
sem, trav = sess.run(["semantic_logits", "traversability_logits"], {"image": x})
sem[0].argmax(axis=0).astype(np.uint8).tofile(labels_out)
t = trav[0].astype(np.float64)
e = np.exp(t - t.max(axis=0, keepdims=True))
(e[1] / e.sum(axis=0)).astype(np.float32).tofile(trav_out)
"#;

#[test]
fn rust_labels_match_python_onnxruntime() {
    let root = common::repo_root();
    let python = root.join(".venv").join("bin").join("python");
    if !python.exists() {
        mlmap_core::testing::skip(&format!(
            "rust_labels_match_python_onnxruntime: {} does not exist (run scripts/setup.sh)",
            python.display()
        ));
        return;
    }
    if !common::runtime_available("rust_labels_match_python_onnxruntime") {
        return;
    }
    let model = common::model_path();
    assert!(model.is_file(), "committed model {} is missing", model.display());

    // The upper 128×96 middle of a synthetic camera frame: ground and the scene beyond.
    let frame = common::world().camera(3);
    let (w, h) = (128, 96);
    let rgb = crop(&frame.rgbd.rgb, frame.rgbd.width, (frame.rgbd.width - w) / 2, (frame.rgbd.height - h) / 2, w, h);

    let dir = tempfile::tempdir().unwrap();
    let image = dir.path().join("image.rgb");
    let labels_file = dir.path().join("labels.u8");
    let trav_file = dir.path().join("trav.f32");
    std::fs::write(&image, &rgb).unwrap();
    let status = Command::new(&python)
        .arg("-c")
        .arg(SCRIPT)
        .arg(&model)
        .arg(&image)
        .arg(w.to_string())
        .arg(h.to_string())
        .arg(&labels_file)
        .arg(&trav_file)
        .status()
        .expect("run python");
    if !status.success() {
        mlmap_core::testing::skip(&format!(
            "rust_labels_match_python_onnxruntime: the Python onnxruntime script failed ({status})"
        ));
        return;
    }
    let py_labels = std::fs::read(&labels_file).unwrap();
    let py_trav: Vec<f32> = std::fs::read(&trav_file)
        .unwrap()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();

    let mut segmenter = Segmenter::load(&model, 1).expect("load the committed model");
    let seg = segmenter.segment(&rgb, w, h).expect("segment");
    assert_eq!(seg.num_classes, 14);
    assert_eq!(seg.classes.len(), w * h);
    assert_eq!(seg.class_probabilities.len(), 14 * w * h);
    assert_eq!(py_labels.len(), w * h);

    let mut mismatches = 0;
    for i in 0..w * h {
        if seg.classes[i] != py_labels[i] {
            // Only a numerical near-tie may flip the arg-max.
            let ours = seg.class_probabilities[seg.classes[i] as usize * w * h + i];
            let theirs = seg.class_probabilities[py_labels[i] as usize * w * h + i];
            assert!(
                (ours - theirs).abs() < 1e-4,
                "pixel {i}: rust {} ({ours}) vs python {} ({theirs})",
                seg.classes[i],
                py_labels[i]
            );
            mismatches += 1;
        }
        assert!((seg.traversable_probability[i] - py_trav[i]).abs() < 1e-4, "pixel {i}: traversability");
        let sum: f32 = (0..14).map(|c| seg.class_probabilities[c * w * h + i]).sum();
        assert!((sum - 1.0).abs() < 1e-4);
    }
    assert!(mismatches <= w * h / 1000, "{mismatches} label mismatches");
    eprintln!("{mismatches} of {} labels differ (near-ties)", w * h);
    let distinct: std::collections::BTreeSet<u8> = seg.classes.iter().copied().collect();
    assert!(distinct.len() >= 2, "the model should see more than one class here: {distinct:?}");
}
