"""Inference time and parameters of the STL and MTL networks (the paper's
Table "mtl_timing"), with PyTorch and onnxruntime.

Median wall time of one forward pass (batch 1, default 192×256 RGB) over
``--runs`` runs after ``--warmup`` runs, on ``--threads`` threads, for each
STL network alone, both STL networks, the MTL baseline and the MTL with
attention.  The ONNX models come from ``export.export_onnx`` (ImageNet
normalisation in the graph) and pass its parity check.  The time does not
depend on the weights, so the networks are built from the preset (random
initialisation, seeded, eval mode).

    python -m mlmap_training.timing --out DIR [--preset tiny --n-bottleneck 1 --semantic-classes 14]

writes ``DIR/*.onnx``, ``DIR/timing.json`` and ``DIR/timing.md``.
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Callable, Dict, List, Sequence, Tuple

import numpy as np
import torch

from . import DEFAULT_TASKS
from .export import export_onnx, output_names, parity_check
from .model import ModelConfig, SegmentationModel
from .report import write_report
from .train import seed_everything


def median_ms(fn: Callable[[], object], runs: int, warmup: int) -> Dict[str, float]:
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(1e3 * (time.perf_counter() - t0))
    return {"median": float(np.median(times)), "min": min(times), "max": max(times)}


def networks(model_cfg: ModelConfig) -> List[Tuple[str, torch.nn.Module, List[str]]]:
    """(name, module, tasks): each STL network, STL (both), MTL baseline, MTL attention."""
    out = []
    for variant in ("stl", "mtl_baseline", "mtl_attention"):
        seed_everything(0)
        d = model_cfg.to_dict()
        d.update(variant=variant)
        m = SegmentationModel(ModelConfig(**d)).eval()
        if variant == "stl":
            out += [(f"stl_{t}", net, [t]) for t, net in m.net.nets.items()]
        out.append((variant, m, list(m.tasks)))
    return out


def time_networks(model_cfg: ModelConfig, onnx_dir: str, size: Sequence[int] = (192, 256),
                  runs: int = 30, warmup: int = 5, threads: int = 2) -> List[dict]:
    import onnxruntime as ort

    torch.set_num_threads(threads)
    so = ort.SessionOptions()
    so.intra_op_num_threads = threads
    so.inter_op_num_threads = 1
    x = torch.rand(1, 3, *size)
    rows = []
    for name, net, tasks in networks(model_cfg):
        path = export_onnx(net, os.path.join(onnx_dir, f"{name}.onnx"), tasks, tuple(size))
        parity = max(parity_check(net, path, sizes=[tuple(size)]).values())
        sess = ort.InferenceSession(path, so, providers=["CPUExecutionProvider"])
        feed = {"image": x.numpy()}
        with torch.no_grad():
            # the ONNX graph normalises its input; the torch model takes x as is (same cost)
            t_torch = median_ms(lambda: net(x), runs, warmup)
        t_ort = median_ms(lambda: sess.run(output_names(tasks), feed), runs, warmup)
        params = sum(p.numel() for p in net.parameters())
        rows.append({"network": name, "tasks": tasks, "params": params,
                     "params_per_task": params / len(tasks), "torch_ms": t_torch, "ort_ms": t_ort,
                     "onnx": os.path.basename(path), "onnx_bytes": os.path.getsize(path),
                     "parity_max_abs_diff": parity})
    return rows


def markdown_table(rows: List[dict]) -> str:
    def ms(t: dict) -> str:
        return f"{t['median']:.1f} ({t['min']:.1f}–{t['max']:.1f})"

    lines = ["| network | tasks | parameters (M) | parameters per task (M) | PyTorch ms/image, median "
             "(min–max) | PyTorch ms per task | onnxruntime ms/image, median (min–max) | "
             "onnxruntime ms per task | ONNX MB |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        k = len(r["tasks"])
        lines.append(f"| {r['network']} | {', '.join(r['tasks'])} | {r['params'] / 1e6:.3f} "
                     f"| {r['params_per_task'] / 1e6:.3f} | {ms(r['torch_ms'])} "
                     f"| {r['torch_ms']['median'] / k:.1f} | {ms(r['ort_ms'])} "
                     f"| {r['ort_ms']['median'] / k:.1f} | {r['onnx_bytes'] / 1e6:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True)
    ap.add_argument("--preset", choices=["tiny", "small", "wrn38"], default="tiny")
    ap.add_argument("--width", type=int)
    ap.add_argument("--n-bottleneck", type=int)
    ap.add_argument("--semantic-classes", type=int, default=DEFAULT_TASKS["semantic"])
    ap.add_argument("--size", type=int, nargs=2, default=[192, 256], metavar=("H", "W"))
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--warmup", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args(argv)

    tasks = dict(DEFAULT_TASKS, semantic=a.semantic_classes)
    kw = {k: v for k, v in (("width", a.width), ("n_bottleneck", a.n_bottleneck)) if v is not None}
    model_cfg = ModelConfig.preset(a.preset, tasks=tasks, **kw)
    os.makedirs(a.out, exist_ok=True)
    rows = time_networks(model_cfg, a.out, a.size, a.runs, a.warmup, a.threads)
    res = {"model_config": model_cfg.to_dict(), "size": a.size, "batch": 1, "runs": a.runs,
           "warmup": a.warmup, "threads": a.threads, "torch": torch.__version__, "rows": rows}
    import onnxruntime

    res["onnxruntime"] = onnxruntime.__version__
    write_report(a.out, "timing", res, markdown_table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
