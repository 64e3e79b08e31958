"""Image-weighted cross-entropy (per task) and the weighted multitask sum
L_MTL = sum_k w_k L_k (paper eq. total_loss)."""

from __future__ import annotations

from typing import Dict, Mapping, Optional

import torch
import torch.nn.functional as F

from . import IGNORE_INDEX


def image_class_weights(target: torch.Tensor, num_classes: int, wt_bound: float = 1.0,
                        ignore_index: int = IGNORE_INDEX) -> torch.Tensor:
    """w_c = 1 + wt_bound * (1 - h_c) for classes present in the image
    (h = normalised label histogram over non-ignored pixels), 1 otherwise."""
    valid = target[target != ignore_index]
    if valid.numel() == 0:
        return torch.ones(num_classes)
    hist = torch.bincount(valid.reshape(-1), minlength=num_classes)[:num_classes].float()
    h = hist / hist.sum()
    return torch.where(hist > 0, 1.0 + wt_bound * (1.0 - h), torch.ones_like(h))


def image_weighted_ce(logits: torch.Tensor, target: torch.Tensor, wt_bound: float = 1.0,
                      ignore_index: int = IGNORE_INDEX, reduction: str = "sum") -> torch.Tensor:
    """Per-image class-weighted CE (weighted mean over the image's valid pixels),
    reduced over the batch with ``reduction`` ('sum' as the reference, or 'mean').
    Images whose pixels are all ignored contribute 0."""
    n, c = logits.shape[:2]
    total = logits.new_zeros(())
    for i in range(n):
        t = target[i]
        if not bool((t != ignore_index).any()):
            continue
        w = image_class_weights(t, c, wt_bound, ignore_index).to(logits)
        total = total + F.cross_entropy(logits[i:i + 1], t[None], weight=w,
                                        ignore_index=ignore_index, reduction="mean")
    if reduction == "mean":
        total = total / n
    elif reduction != "sum":
        raise ValueError("reduction must be 'sum' or 'mean'")
    return total


def multitask_loss(outputs: Mapping[str, torch.Tensor], targets: Mapping[str, torch.Tensor],
                   task_weights: Optional[Mapping[str, float]] = None, wt_bound: float = 1.0,
                   reduction: str = "sum"):
    """Returns (total, {task: loss}); total = sum_k w_k L_k (w_k default 1)."""
    per_task: Dict[str, torch.Tensor] = {}
    total = None
    for t, logits in outputs.items():
        lt = image_weighted_ce(logits, targets[t], wt_bound, reduction=reduction)
        per_task[t] = lt
        w = 1.0 if task_weights is None else float(task_weights.get(t, 1.0))
        total = w * lt if total is None else total + w * lt
    return total, per_task
