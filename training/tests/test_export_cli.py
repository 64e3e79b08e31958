import json
import os

import pytest
import torch

from mlmap_training.data import FolderDataset, ProceduralDataset, write_procedural_folder
from mlmap_training.export import export_onnx, parity_check
from mlmap_training.model import ModelConfig, SegmentationModel
from mlmap_training.train import TrainConfig, load_checkpoint, main, seed_everything, train


@pytest.mark.parametrize("variant", ["mtl_attention", "stl"])
def test_onnx_export_parity_dynamic(tmp_path, variant):
    pytest.importorskip("onnxruntime")
    seed_everything(0)
    m = SegmentationModel(ModelConfig.preset("tiny", variant=variant, width=4))
    # a couple of steps so that BN statistics are non-trivial
    train(m, ProceduralDataset(4, 32, 32), TrainConfig(iterations=2, batch_size=2, lr=0.01))
    m.eval()
    path = export_onnx(m, str(tmp_path / "m.onnx"))
    import onnx

    g = onnx.load(path).graph
    assert [i.name for i in g.input] == ["image"]
    assert [o.name for o in g.output] == ["semantic_logits", "traversability_logits"]
    diff = parity_check(m, path, sizes=[(64, 64), (48, 80)], batch=2)
    assert max(diff.values()) < 1e-4, diff


def test_folder_dataset_and_cli(tmp_path):
    data = write_procedural_folder(str(tmp_path / "data"), n=4, height=32, width=32)
    ds = FolderDataset(data)
    assert len(ds) == 4
    ref = ProceduralDataset(4, 32, 32)
    x, y = ds[1]
    x2, y2 = ref[1]
    assert torch.allclose(x, x2) and torch.equal(y["semantic"], y2["semantic"])
    assert ds.infer_num_classes()["traversability"] == 2
    out = tmp_path / "out"
    rc = main(["--data", data, "--out", str(out), "--iterations", "2", "--batch-size", "2",
               "--width", "4", "--variant", "mtl_baseline"])
    assert rc == 0
    res = json.loads((out / "result.json").read_text())
    assert set(res["train_miou"]) == {"semantic", "traversability"}
    m = load_checkpoint(str(out / "model.pt"))
    assert m.config.variant == "mtl_baseline"
    assert os.path.getsize(out / "train_log.jsonl") > 0
