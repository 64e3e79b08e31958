"""The paper's ablation study (Table "ablation_multitask") on a folder dataset.

Trains four settings with the same data, seed, iterations and schedule and
evaluates them on a held-out folder:

1. ``stl``: one network per task (``--variant stl``);
2. ``mtl_fixed``: MTL without attention, shared parameters fixed.  The paper
   starts every setting from a pretrained (Cityscapes) network; without one, a
   frozen *random* encoder would say nothing, so the shared encoder is taken
   from the STL semantic network of setting 1 and frozen (BN statistics
   included); only the decoders train;
3. ``mtl_baseline``: MTL without attention, all parameters trained;
4. ``mtl_attention``: MTL with task-specific attention, all parameters trained.

Δ_MTL (percent) is computed against the STL row.

    python -m mlmap_training.ablation --train DIR --val DIR --out DIR [--iterations N] ...

writes ``DIR/<row>/model.pt``, ``DIR/ablation.json`` and ``DIR/ablation.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import asdict
from typing import Dict, List, Optional

import torch

from .data import FolderDataset
from .evaluate import evaluate_onnx
from .metrics import delta_mtl
from .model import ModelConfig, SegmentationModel
from .report import write_report
from .train import TrainConfig, evaluate, save_checkpoint, seed_everything, train

ROWS = [  # (name, paper setting, variant, freeze_shared)
    ("stl", "STL", "stl", False),
    ("mtl_fixed", "MTL w/o attentions, fixed", "mtl_baseline", True),
    ("mtl_baseline", "MTL w/o attentions", "mtl_baseline", False),
    ("mtl_attention", "MTL w/ attentions", "mtl_attention", False),
]


def n_params(module: torch.nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


def run_ablation(train_ds, val_ds, model_cfg: ModelConfig, train_cfg: TrainConfig, out: str,
                 rows: Optional[List[str]] = None, log=print) -> dict:
    """Train and evaluate the ablation rows (all of them by default; ``stl``
    is always included: it is the Δ_MTL reference and the fixed row's encoder)."""
    wanted = set(rows or [r[0] for r in ROWS]) | {"stl"}
    results: List[dict] = []
    stl_model = None
    for name, setting, variant, freeze in ROWS:
        if name not in wanted:
            continue
        seed_everything(train_cfg.seed)
        d = model_cfg.to_dict()
        d.update(variant=variant, freeze_shared=freeze)
        model = SegmentationModel(ModelConfig(**d))
        if freeze:
            model.net.encoder.load_state_dict(stl_model.net.nets["semantic"].encoder.state_dict())
        t0 = time.time()
        train(model, train_ds, train_cfg, lambda rec: log(json.dumps({"row": name, **rec})))
        seconds = time.time() - t0
        row = {"row": name, "setting": setting, "variant": variant, "freeze_shared": freeze,
               "seconds": round(seconds, 1), "params": n_params(model),
               "trainable_params": sum(p.numel() for p in model.parameters() if p.requires_grad),
               "train_miou": evaluate(model, train_ds), "val_miou": evaluate(model, val_ds)}
        if variant == "stl":
            stl_model = model
            row["params_per_task"] = {t: n_params(n) for t, n in model.net.nets.items()}
        os.makedirs(os.path.join(out, name), exist_ok=True)
        save_checkpoint(os.path.join(out, name, "model.pt"), model, {"train_config": asdict(train_cfg)})
        results.append(row)
        log(json.dumps({k: row[k] for k in ("row", "seconds", "val_miou")}))
    stl = results[0]["val_miou"]
    for r in results:
        r["delta_mtl_pct"] = 100.0 * delta_mtl(r["val_miou"], stl)
    return {"model_config": model_cfg.to_dict(), "train_config": asdict(train_cfg),
            "train_frames": len(train_ds), "val_frames": len(val_ds), "rows": results}


def markdown_table(res: dict) -> str:
    lines = ["| setting | semantic mIoU (%) | traversability mIoU (%) | Δ_MTL (%) | parameters | "
             "trainable | train s |",
             "|---|---|---|---|---|---|---|"]
    for r in res["rows"]:
        v = r["val_miou"]
        lines.append(f"| {r['setting']} | {100 * v['semantic']:.2f} | {100 * v['traversability']:.2f} "
                     f"| {r['delta_mtl_pct']:+.2f} | {r['params']:,} | {r['trainable_params']:,} "
                     f"| {r['seconds']:.0f} |")
    for r in res.get("references", []):
        v = r["val_miou"]
        lines.append(f"| {r['setting']} | {100 * v['semantic']:.2f} | {100 * v['traversability']:.2f} "
                     f"| {r['delta_mtl_pct']:+.2f} | | | |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--train", required=True, help="training folder (rgb/, semantic/, traversability/)")
    ap.add_argument("--val", required=True, help="held-out folder (same layout)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--rows", nargs="+", choices=[r[0] for r in ROWS], help="default: all")
    ap.add_argument("--compare-onnx", nargs="+", default=[], metavar="ONNX",
                    help="also evaluate these exported models on --val (reference rows)")
    ap.add_argument("--preset", choices=["tiny", "small", "wrn38"], default="tiny")
    ap.add_argument("--width", type=int)
    ap.add_argument("--n-bottleneck", type=int)
    ap.add_argument("--semantic-classes", type=int, help="default: inferred from labels")
    ap.add_argument("--iterations", type=int, default=300)
    ap.add_argument("--batch-size", type=int, default=4)
    ap.add_argument("--lr", type=float, default=0.01)
    ap.add_argument("--loss-reduction", choices=["sum", "mean"], default="mean")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args(argv)

    torch.set_num_threads(a.threads)
    train_ds = FolderDataset(a.train)
    tasks = train_ds.infer_num_classes()
    if a.semantic_classes:
        tasks["semantic"] = a.semantic_classes
    val_ds = FolderDataset(a.val, list(tasks))
    kw = {k: v for k, v in (("width", a.width), ("n_bottleneck", a.n_bottleneck)) if v is not None}
    model_cfg = ModelConfig.preset(a.preset, tasks=tasks, **kw)
    train_cfg = TrainConfig(iterations=a.iterations, batch_size=a.batch_size, lr=a.lr,
                            loss_reduction=a.loss_reduction, seed=a.seed, log_every=50)
    os.makedirs(a.out, exist_ok=True)
    res = run_ablation(train_ds, val_ds, model_cfg, train_cfg, a.out, a.rows)
    stl = res["rows"][0]["val_miou"]
    res["references"] = []
    for path in a.compare_onnx:
        v = evaluate_onnx(path, val_ds, tasks)
        res["references"].append({"setting": f"`{os.path.basename(path)}`", "onnx": path, "val_miou": v,
                                  "delta_mtl_pct": 100.0 * delta_mtl(v, stl)})
    write_report(a.out, "ablation", res, markdown_table(res))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
