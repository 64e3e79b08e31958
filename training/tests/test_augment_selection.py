import json

import torch

from mlmap_training.augment import AugmentConfig, augment
from mlmap_training.data import FolderDataset, ProceduralDataset, write_procedural_folder
from mlmap_training.train import evaluate, load_checkpoint, main


def _sample():
    image, targets = ProceduralDataset(1, 32, 48, seed=3).unit(0)
    return image, targets


def test_labels_move_with_the_image():
    image, targets = _sample()
    # Encode each pixel's class in the red channel: a flip or crop must keep them together.
    coded = image.clone()
    coded[0] = targets["semantic"].float() / 255.0
    geometric = AugmentConfig(flip=1.0, brightness=0.0, contrast=0.0, saturation=0.0, noise=0.0, min_crop=1.0)
    out, moved = augment(coded, targets, torch.Generator().manual_seed(0), geometric)
    assert torch.equal(moved["semantic"], targets["semantic"].flip(-1))
    assert torch.equal((out[0] * 255.0).round().long(), moved["semantic"])


def test_augmentation_is_seeded_and_keeps_label_values():
    image, targets = _sample()
    a = augment(image, targets, torch.Generator().manual_seed(5))
    b = augment(image, targets, torch.Generator().manual_seed(5))
    c = augment(image, targets, torch.Generator().manual_seed(6))
    assert torch.equal(a[0], b[0]) and torch.equal(a[1]["semantic"], b[1]["semantic"])
    assert not torch.equal(a[0], c[0])
    assert a[0].shape == image.shape and a[0].min() >= 0.0 and a[0].max() <= 1.0
    for t, v in a[1].items():
        assert set(v.unique().tolist()) <= set(targets[t].unique().tolist()), t


def test_validation_selects_the_best_iteration(tmp_path):
    train = write_procedural_folder(str(tmp_path / "train"), n=6, height=32, width=32, seed=1)
    other = write_procedural_folder(str(tmp_path / "train2"), n=2, height=32, width=32, seed=2)
    val = write_procedural_folder(str(tmp_path / "val"), n=3, height=32, width=32, seed=9)
    assert len(FolderDataset([train, other])) == 8
    out = tmp_path / "out"
    rc = main(["--data", train, other, "--val-data", val, "--val-every", "2", "--augment", "--out", str(out),
               "--iterations", "6", "--batch-size", "2", "--width", "4", "--lr", "0.01"])
    assert rc == 0
    res = json.loads((out / "result.json").read_text())
    history = res["val_history"]
    assert [h["iteration"] for h in history] == [1, 3, 5]
    best = max(history, key=lambda h: h["score"])
    assert res["best_iteration"] == best["iteration"] and res["val_miou"] == best["val_miou"]
    assert res["train_config"]["augment"] is True
    # The saved model is the selected one, not the last.
    saved = evaluate(load_checkpoint(str(out / "model.pt")), FolderDataset(val))
    assert all(abs(saved[t] - best["val_miou"][t]) < 1e-9 for t in saved), (saved, best)


def test_onnx_scores_match_the_torch_model(tmp_path):
    import pytest

    pytest.importorskip("onnxruntime")
    from mlmap_training.evaluate import evaluate_onnx
    from mlmap_training.export import export_onnx

    data = write_procedural_folder(str(tmp_path / "data"), n=4, height=32, width=32, seed=4)
    out = tmp_path / "out"
    assert main(["--data", data, "--out", str(out), "--iterations", "4", "--batch-size", "2", "--width", "4",
                 "--lr", "0.01"]) == 0
    model = load_checkpoint(str(out / "model.pt"))
    path = export_onnx(model, str(tmp_path / "m.onnx"))
    want = evaluate(model, FolderDataset(data))
    got = evaluate_onnx(path, FolderDataset(data), dict(model.config.tasks))
    assert set(got) == set(want)
    assert all(abs(got[t] - want[t]) < 1e-3 for t in want), (got, want)
