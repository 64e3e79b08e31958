"""ONNX export and onnxruntime parity check.

Graph interface: input ``image`` float32 (N, 3, H, W), outputs
``<task>_logits`` float32 (N, C_task, H, W) (``semantic_logits``,
``traversability_logits``), N/H/W dynamic, opset 13.

With ``normalize=True`` (default) ``image`` is RGB in [0, 1] and the ImageNet
normalisation is part of the graph; with ``normalize=False`` the caller feeds
already-normalised images (what the PyTorch model takes).

    python -m mlmap_training.export --checkpoint OUT/model.pt --onnx model.onnx [--check]
"""

from __future__ import annotations

import argparse
import json
from typing import Dict, List, Sequence, Tuple

import numpy as np
import torch
import torch.nn as nn

from . import IMAGENET_MEAN, IMAGENET_STD


class ExportWrapper(nn.Module):
    def __init__(self, model: nn.Module, tasks: Sequence[str], normalize: bool = True):
        super().__init__()
        self.model = model
        self.tasks = list(tasks)
        self.normalize = normalize
        self.register_buffer("mean", torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1))
        self.register_buffer("std", torch.tensor(IMAGENET_STD).view(1, 3, 1, 1))

    def forward(self, image: torch.Tensor):
        x = (image - self.mean) / self.std if self.normalize else image
        out = self.model(x)
        return tuple(out[t] for t in self.tasks)


def output_names(tasks: Sequence[str]) -> List[str]:
    return [f"{t}_logits" for t in tasks]


def export_onnx(model: nn.Module, path: str, tasks: Sequence[str] = None,
                sample_size: Tuple[int, int] = (64, 64), opset: int = 13,
                normalize: bool = True) -> str:
    tasks = list(tasks or model.tasks)
    wrapper = ExportWrapper(model, tasks, normalize).eval()
    dummy = torch.rand(1, 3, *sample_size)
    names = output_names(tasks)
    dyn = {"image": {0: "batch", 2: "height", 3: "width"}}
    dyn.update({n: {0: "batch", 2: "height", 3: "width"} for n in names})
    with torch.no_grad():
        torch.onnx.export(wrapper, dummy, path, input_names=["image"], output_names=names,
                          dynamic_axes=dyn, opset_version=opset, do_constant_folding=True)
    import onnx

    onnx.checker.check_model(onnx.load(path))
    return path


def parity_check(model: nn.Module, path: str, sizes: Sequence[Tuple[int, int]] = ((64, 64), (48, 80)),
                 batch: int = 1, normalize: bool = True, seed: int = 0) -> Dict[str, float]:
    """Max |torch - onnxruntime| over all logits, per output name, over ``sizes``."""
    import onnxruntime as ort

    tasks = list(model.tasks)
    wrapper = ExportWrapper(model, tasks, normalize).eval()
    sess = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
    gen = torch.Generator().manual_seed(seed)
    worst = {n: 0.0 for n in output_names(tasks)}
    for h, w in sizes:
        x = torch.rand(batch, 3, h, w, generator=gen)
        with torch.no_grad():
            ref = [o.numpy() for o in wrapper(x)]
        got = sess.run(output_names(tasks), {"image": x.numpy()})
        for n, r, g in zip(output_names(tasks), ref, got):
            if r.shape != g.shape:
                raise AssertionError(f"{n}: shape {g.shape} != {r.shape} at size {(h, w)}")
            worst[n] = max(worst[n], float(np.abs(r - g).max()))
    return worst


def main(argv=None) -> int:
    from .train import load_checkpoint

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--onnx", required=True)
    ap.add_argument("--opset", type=int, default=13)
    ap.add_argument("--no-normalize", action="store_true",
                    help="do not put ImageNet normalisation in the graph")
    ap.add_argument("--check", action="store_true", help="run the onnxruntime parity check")
    a = ap.parse_args(argv)
    model = load_checkpoint(a.checkpoint)
    export_onnx(model, a.onnx, opset=a.opset, normalize=not a.no_normalize)
    print(f"wrote {a.onnx}")
    if a.check:
        res = parity_check(model, a.onnx, normalize=not a.no_normalize)
        print(json.dumps({"max_abs_diff": res}))
        if max(res.values()) >= 1e-4:
            return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
