"""Per-task mIoU of an exported ONNX model on folders of labelled frames.

    python -m mlmap_training.evaluate --onnx ../models/mtl_tiny.onnx --data DIR [DIR ...]

Scores the graph the Rust side runs (onnxruntime, input in [0, 1]), so a
committed model can be compared with a new one on the same validation or
test worlds. Prints JSON: per task the pooled mIoU over all frames.
"""

from __future__ import annotations

import argparse
import json
from typing import Dict

import numpy as np

from . import IGNORE_INDEX
from .data import FolderDataset
from .export import output_names
from .metrics import ConfusionMeter


def evaluate_onnx(path: str, dataset, classes: Dict[str, int]) -> Dict[str, float]:
    """Per-task mIoU of an exported model on ``dataset`` (a ``FolderDataset``
    or ``ProceduralDataset``: its images are read in [0, 1], as the graph takes them)."""
    import onnxruntime as ort

    sess = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
    tasks = list(classes)
    names = output_names(tasks)
    meters = {t: ConfusionMeter(classes[t], IGNORE_INDEX) for t in tasks}
    for i in range(len(dataset)):
        image, targets = dataset.unit(i)
        out = sess.run(names, {"image": image[None].numpy()})
        for t, logits in zip(tasks, out):
            meters[t].update(np.argmax(logits, axis=1), targets[t][None].numpy())
    return {t: m.miou() for t, m in meters.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--onnx", required=True)
    ap.add_argument("--data", nargs="+", required=True, help="folders with rgb/, semantic/, traversability/")
    ap.add_argument("--semantic-classes", type=int, default=14)
    a = ap.parse_args(argv)
    classes = {"semantic": a.semantic_classes, "traversability": 2}
    dataset = FolderDataset(a.data, list(classes))
    miou = evaluate_onnx(a.onnx, dataset, classes)
    print(json.dumps({"onnx": a.onnx, "frames": len(dataset), "miou": miou}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
