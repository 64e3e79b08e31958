"""Confusion-matrix mIoU (ignore 255) and the multitask performance Delta_MTL
(paper eq. mtl_metric, after Vandenhende et al.)."""

from __future__ import annotations

from typing import Mapping, Optional, Sequence, Union

import numpy as np

from . import IGNORE_INDEX


def confusion_matrix(pred, target, num_classes: int, ignore_index: int = IGNORE_INDEX) -> np.ndarray:
    """Rows = ground truth, columns = prediction; ignored pixels are skipped."""
    pred = np.asarray(pred).reshape(-1).astype(np.int64)
    target = np.asarray(target).reshape(-1).astype(np.int64)
    keep = (target != ignore_index) & (target >= 0) & (target < num_classes)
    idx = target[keep] * num_classes + pred[keep]
    return np.bincount(idx, minlength=num_classes * num_classes).reshape(num_classes, num_classes)


def iou_per_class(conf: np.ndarray) -> np.ndarray:
    """IoU_c = TP / (TP + FP + FN); NaN for classes absent from both GT and prediction."""
    conf = np.asarray(conf, dtype=np.float64)
    tp = np.diag(conf)
    union = conf.sum(0) + conf.sum(1) - tp
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(union > 0, tp / np.where(union > 0, union, 1), np.nan)


def mean_iou(conf: np.ndarray) -> float:
    iou = iou_per_class(conf)
    return float(np.nanmean(iou)) if np.any(~np.isnan(iou)) else float("nan")


class ConfusionMeter:
    def __init__(self, num_classes: int, ignore_index: int = IGNORE_INDEX):
        self.num_classes = num_classes
        self.ignore_index = ignore_index
        self.conf = np.zeros((num_classes, num_classes), dtype=np.int64)

    def update(self, pred, target):
        self.conf += confusion_matrix(pred, target, self.num_classes, self.ignore_index)

    def miou(self) -> float:
        return mean_iou(self.conf)


def delta_mtl(mtl: Union[Mapping[str, float], Sequence[float]],
              stl: Union[Mapping[str, float], Sequence[float]],
              lower_is_better: Optional[Union[Mapping[str, bool], Sequence[bool]]] = None) -> float:
    """Delta_MTL = 1/K sum_i (-1)^{l_i} (M_{m,i} - M_{s,i}) / M_{s,i}.

    Returned as a fraction (multiply by 100 for the paper's %).  ``l_i`` = 1
    (``lower_is_better``) flips the sign for metrics where lower is better;
    mIoU has l_i = 0 (the default)."""
    if isinstance(mtl, Mapping):
        keys = list(mtl)
        m = [float(mtl[k]) for k in keys]
        s = [float(stl[k]) for k in keys]  # type: ignore[index]
        if lower_is_better is None:
            l = [False] * len(keys)
        elif isinstance(lower_is_better, Mapping):
            l = [bool(lower_is_better.get(k, False)) for k in keys]
        else:
            l = list(lower_is_better)
    else:
        m = [float(v) for v in mtl]
        s = [float(v) for v in stl]  # type: ignore[union-attr]
        l = [False] * len(m) if lower_is_better is None else list(lower_is_better)  # type: ignore[arg-type]
    if not (len(m) == len(s) == len(l)) or len(m) == 0:
        raise ValueError("mtl, stl and lower_is_better must have the same non-zero length")
    return sum((-1.0) ** int(li) * (mi - si) / si for mi, si, li in zip(m, s, l)) / len(m)
