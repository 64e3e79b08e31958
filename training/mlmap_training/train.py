"""Seeded, reproducible training loop (SGD + poly LR) and CLI.

    python -m mlmap_training.train --data DIR [DIR ...] --out DIR [--variant mtl_attention] ...
    python -m mlmap_training.train --procedural 32 --out DIR      # synthetic data

With ``--val-data`` (folders of worlds never trained on) the model is scored
every ``--val-every`` iterations and the best one by the mean of the tasks'
validation mIoU is kept (model selection); ``--augment`` flips, crops,
colour-jitters and adds noise to each training sample (``augment.py``).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import time
from dataclasses import asdict, dataclass, field
from typing import Dict, List, Optional

import numpy as np
import torch

from . import IGNORE_INDEX
from .augment import augment
from .data import FolderDataset, ProceduralDataset, collate, normalize_unit
from .loss import multitask_loss
from .metrics import ConfusionMeter
from .model import ModelConfig, SegmentationModel, VARIANTS


@dataclass
class TrainConfig:
    iterations: int = 100
    batch_size: int = 4
    lr: float = 1e-3
    momentum: float = 0.9
    weight_decay: float = 1e-4
    poly_power: float = 1.0
    wt_bound: float = 1.0
    loss_reduction: str = "sum"
    task_weights: Dict[str, float] = field(default_factory=dict)
    seed: int = 0
    log_every: int = 10
    augment: bool = False
    val_every: int = 0


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def poly_lr(base_lr: float, it: int, max_it: int, power: float) -> float:
    return base_lr * (1.0 - it / max_it) ** power


def train(model: SegmentationModel, dataset, cfg: TrainConfig, log=None,
          validate=None) -> List[Dict[str, float]]:
    """Train in place; returns per-iteration {'total', task: loss, 'lr'}.

    Deterministic for a given seed, dataset and thread count: the model is not
    re-initialised here (build it after ``seed_everything``), the sampling order
    comes from a dedicated torch.Generator seeded with ``cfg.seed``, the
    augmentation from another. ``validate(iteration)`` is called every
    ``cfg.val_every`` iterations and after the last (the model in eval mode)."""
    gen = torch.Generator().manual_seed(cfg.seed)
    aug_gen = torch.Generator().manual_seed(cfg.seed + 1)

    def sample(i: int):
        if not cfg.augment:
            return dataset[i]
        image, targets = augment(*dataset.unit(i), aug_gen)
        return normalize_unit(image), targets

    params = [p for p in model.parameters() if p.requires_grad]
    opt = torch.optim.SGD(params, lr=cfg.lr, momentum=cfg.momentum,
                          weight_decay=cfg.weight_decay)
    model.train()
    history: List[Dict[str, float]] = []
    order: List[int] = []
    for it in range(cfg.iterations):
        idx = []
        while len(idx) < cfg.batch_size:
            if not order:
                order = torch.randperm(len(dataset), generator=gen).tolist()
            idx.append(order.pop(0))
        images, targets = collate([sample(i) for i in idx])
        lr = poly_lr(cfg.lr, it, cfg.iterations, cfg.poly_power)
        for g in opt.param_groups:
            g["lr"] = lr
        outputs = model(images)
        total, per_task = multitask_loss(outputs, targets, cfg.task_weights or None,
                                         cfg.wt_bound, cfg.loss_reduction)
        opt.zero_grad(set_to_none=True)
        total.backward()
        opt.step()
        rec = {"iteration": it, "lr": lr, "total": float(total)}
        rec.update({t: float(v) for t, v in per_task.items()})
        history.append(rec)
        if log is not None and (it % cfg.log_every == 0 or it == cfg.iterations - 1):
            log(rec)
        last = it == cfg.iterations - 1
        if validate is not None and ((cfg.val_every and (it + 1) % cfg.val_every == 0) or last):
            validate(it)
            model.train()
    return history


@torch.no_grad()
def evaluate(model: SegmentationModel, dataset, batch_size: int = 4) -> Dict[str, float]:
    """Per-task mIoU (argmax of logits, ignore 255)."""
    model.eval()
    meters = {t: ConfusionMeter(n, IGNORE_INDEX) for t, n in model.config.tasks.items()}
    for s in range(0, len(dataset), batch_size):
        images, targets = collate([dataset[i] for i in range(s, min(len(dataset), s + batch_size))])
        out = model(images)
        for t, m in meters.items():
            m.update(out[t].argmax(1).numpy(), targets[t].numpy())
    return {t: m.miou() for t, m in meters.items()}


def save_checkpoint(path: str, model: SegmentationModel, extra: Optional[dict] = None) -> None:
    torch.save({"model_config": model.config.to_dict(), "state_dict": model.state_dict(),
                **(extra or {})}, path)


def load_checkpoint(path: str) -> SegmentationModel:
    ck = torch.load(path, map_location="cpu")
    model = SegmentationModel(ModelConfig(**ck["model_config"]))
    model.load_state_dict(ck["state_dict"])
    model.eval()
    return model


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--data", nargs="+", help="folders with rgb/, semantic/, traversability/")
    src.add_argument("--procedural", type=int, metavar="N", help="use N synthetic images")
    ap.add_argument("--val-data", nargs="+", help="validation folders (same layout): model selection")
    ap.add_argument("--val-every", type=int, default=0, help="validate every N iterations (0: at the end)")
    ap.add_argument("--augment", action="store_true", help="flips, crops, colour jitter, noise")
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--variant", choices=VARIANTS, default="mtl_attention")
    ap.add_argument("--freeze-shared", action="store_true")
    ap.add_argument("--preset", choices=["tiny", "small", "wrn38"], default="tiny")
    ap.add_argument("--width", type=int)
    ap.add_argument("--depth", type=int, nargs="+", help="blocks per stage (1 or 4 ints)")
    ap.add_argument("--n-bottleneck", type=int)
    ap.add_argument("--semantic-classes", type=int, help="default: inferred from labels")
    ap.add_argument("--size", type=int, nargs=2, default=[64, 64], metavar=("H", "W"),
                    help="procedural image size")
    ap.add_argument("--iterations", type=int, default=100)
    ap.add_argument("--batch-size", type=int, default=4)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--momentum", type=float, default=0.9)
    ap.add_argument("--weight-decay", type=float, default=1e-4)
    ap.add_argument("--poly-power", type=float, default=1.0)
    ap.add_argument("--wt-bound", type=float, default=1.0)
    ap.add_argument("--loss-reduction", choices=["sum", "mean"], default="sum")
    ap.add_argument("--semantic-weight", type=float, default=1.0)
    ap.add_argument("--traversability-weight", type=float, default=1.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=0, help="torch threads (0 = default)")
    a = ap.parse_args(argv)

    if a.threads:
        torch.set_num_threads(a.threads)
    os.makedirs(a.out, exist_ok=True)
    if a.procedural:
        ds = ProceduralDataset(a.procedural, a.size[0], a.size[1], seed=a.seed)
        tasks = dict(ProceduralDataset.num_classes)
    else:
        ds = FolderDataset(a.data)
        tasks = ds.infer_num_classes()
    if a.semantic_classes:
        tasks["semantic"] = a.semantic_classes
    tasks["traversability"] = max(2, tasks.get("traversability", 2))
    kw = dict(variant=a.variant, freeze_shared=a.freeze_shared, tasks=tasks)
    if a.width:
        kw["width"] = a.width
    if a.depth:
        kw["depth"] = a.depth[0] if len(a.depth) == 1 else a.depth
    if a.n_bottleneck is not None:
        kw["n_bottleneck"] = a.n_bottleneck
    cfg = TrainConfig(iterations=a.iterations, batch_size=a.batch_size, lr=a.lr,
                      momentum=a.momentum, weight_decay=a.weight_decay,
                      poly_power=a.poly_power, wt_bound=a.wt_bound,
                      loss_reduction=a.loss_reduction, seed=a.seed,
                      augment=a.augment, val_every=a.val_every,
                      task_weights={"semantic": a.semantic_weight,
                                    "traversability": a.traversability_weight})
    seed_everything(a.seed)
    model = SegmentationModel(ModelConfig.preset(a.preset, **kw))
    val_ds = FolderDataset(a.val_data, list(tasks)) if a.val_data else None
    # Model selection: every validation's record, and the state of the best mean mIoU (the first on a tie).
    val_history: List[dict] = []
    best_state = None

    t0 = time.time()
    log_path = os.path.join(a.out, "train_log.jsonl")
    with open(log_path, "w") as f:
        def log(rec):
            print(json.dumps(rec), flush=True)
            f.write(json.dumps(rec) + "\n")

        def validate(it: int) -> None:
            nonlocal best_state
            miou = evaluate(model, val_ds)
            rec = {"iteration": it, "val_miou": miou, "score": sum(miou.values()) / len(miou)}
            if all(rec["score"] > h["score"] for h in val_history):
                best_state = {k: v.detach().clone() for k, v in model.state_dict().items()}
            val_history.append(rec)
            log(rec)

        history = train(model, ds, cfg, log, validate if val_ds is not None else None)
    if best_state is not None:
        model.load_state_dict(best_state)
    result = {"model_config": model.config.to_dict(), "train_config": asdict(cfg),
              "seconds": time.time() - t0, "final": history[-1],
              "train_miou": evaluate(model, ds)}
    if val_history:
        best = max(val_history, key=lambda h: h["score"])
        result.update(val_miou=best["val_miou"], best_iteration=best["iteration"], val_history=val_history)
    save_checkpoint(os.path.join(a.out, "model.pt"), model, {"train_config": asdict(cfg)})
    with open(os.path.join(a.out, "result.json"), "w") as f:
        json.dump(result, f, indent=2)
    print(json.dumps({k: result[k] for k in ("seconds", "train_miou")}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
