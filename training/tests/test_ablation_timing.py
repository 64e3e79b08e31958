import json

import pytest
import torch

from mlmap_training import ablation, timing
from mlmap_training.data import write_procedural_folder
from mlmap_training.model import ModelConfig
from mlmap_training.train import load_checkpoint


def test_ablation_rows_and_delta_against_stl(tmp_path):
    pytest.importorskip("onnxruntime")
    train_dir = write_procedural_folder(str(tmp_path / "train"), n=4, height=32, width=32, seed=0)
    val_dir = write_procedural_folder(str(tmp_path / "val"), n=3, height=32, width=32, seed=1)
    out = tmp_path / "out"
    rc = ablation.main(["--train", train_dir, "--val", val_dir, "--out", str(out), "--width", "4",
                        "--iterations", "3", "--batch-size", "2", "--threads", "2"])
    assert rc == 0
    res = json.loads((out / "ablation.json").read_text())
    rows = {r["row"]: r for r in res["rows"]}
    assert list(rows) == ["stl", "mtl_fixed", "mtl_baseline", "mtl_attention"]
    stl = rows["stl"]["val_miou"]
    for r in rows.values():
        m = r["val_miou"]
        expected = 50.0 * sum((m[t] - stl[t]) / stl[t] for t in ("semantic", "traversability"))
        assert r["delta_mtl_pct"] == pytest.approx(expected)
    assert rows["stl"]["delta_mtl_pct"] == 0.0
    assert rows["stl"]["params"] == sum(rows["stl"]["params_per_task"].values())
    # the fixed row's shared encoder is the STL semantic encoder, untouched by its training
    fixed = load_checkpoint(str(out / "mtl_fixed" / "model.pt")).net.encoder.state_dict()
    sem = load_checkpoint(str(out / "stl" / "model.pt")).net.nets["semantic"].encoder.state_dict()
    assert fixed.keys() == sem.keys() and all(torch.equal(fixed[k], sem[k]) for k in fixed)
    assert rows["mtl_fixed"]["trainable_params"] < rows["mtl_fixed"]["params"]
    assert (out / "ablation.md").read_text().count("\n") == 2 + 4


def test_timing_rows(tmp_path):
    pytest.importorskip("onnxruntime")
    cfg = ModelConfig.preset("tiny", width=4)
    rows = {r["network"]: r for r in timing.time_networks(cfg, str(tmp_path), size=(32, 48),
                                                          runs=3, warmup=1)}
    assert list(rows) == ["stl_semantic", "stl_traversability", "stl", "mtl_baseline", "mtl_attention"]
    assert rows["stl"]["params"] == rows["stl_semantic"]["params"] + rows["stl_traversability"]["params"]
    assert rows["mtl_baseline"]["params"] < rows["mtl_attention"]["params"] < rows["stl"]["params"]
    for r in rows.values():
        assert r["torch_ms"]["median"] > 0 and r["ort_ms"]["median"] > 0
        assert r["parity_max_abs_diff"] < 1e-4
        assert (tmp_path / r["onnx"]).exists()
    assert timing.markdown_table(list(rows.values())).count("\n") == 2 + 5
