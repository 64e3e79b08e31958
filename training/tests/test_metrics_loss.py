import math

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from mlmap_training.loss import image_class_weights, image_weighted_ce, multitask_loss
from mlmap_training.metrics import confusion_matrix, delta_mtl, iou_per_class, mean_iou


def test_miou_hand_example():
    gt = np.array([[0, 0, 1, 1], [2, 2, 255, 255]])
    pred = np.array([[0, 1, 1, 1], [2, 0, 2, 0]])
    conf = confusion_matrix(pred, gt, 3)
    # ignored pixels dropped; rows = gt
    assert conf.tolist() == [[1, 1, 0], [0, 2, 0], [1, 0, 1]]
    iou = iou_per_class(conf)
    # class0: tp1 / (1+1+1) ; class1: 2/(2+1) ; class2: 1/(1+1)
    assert np.allclose(iou, [1 / 3, 2 / 3, 1 / 2])
    assert math.isclose(mean_iou(conf), (1 / 3 + 2 / 3 + 1 / 2) / 3)


def test_miou_skips_absent_classes():
    conf = confusion_matrix(np.array([0, 0, 1]), np.array([0, 0, 1]), 4)
    assert math.isclose(mean_iou(conf), 1.0)


def test_delta_mtl_hand_example():
    # paper-style: semantic mIoU 0.60 vs STL 0.50 (+20%), traversability 0.90 vs 1.00 (-10%)
    d = delta_mtl({"semantic": 0.60, "traversability": 0.90},
                  {"semantic": 0.50, "traversability": 1.00})
    assert math.isclose(d, (0.2 - 0.1) / 2)
    # lower-is-better metric flips the sign: error 0.8 vs STL 1.0 is a +20% gain
    d2 = delta_mtl([0.60, 0.8], [0.50, 1.0], lower_is_better=[False, True])
    assert math.isclose(d2, (0.2 + 0.2) / 2)
    assert math.isclose(delta_mtl([1.0], [1.0]), 0.0)


def test_image_class_weights():
    t = torch.tensor([[0, 0, 0, 1], [255, 255, 255, 255]])
    w = image_class_weights(t, 3, wt_bound=1.0)
    assert torch.allclose(w, torch.tensor([1 + 0.25, 1 + 0.75, 1.0]))


def test_image_weighted_ce_matches_manual():
    torch.manual_seed(0)
    logits = torch.randn(2, 3, 2, 2)
    target = torch.tensor([[[0, 0], [1, 255]], [[2, 2], [2, 2]]])
    got = image_weighted_ce(logits, target, wt_bound=2.0)
    total = 0.0
    for i in range(2):
        lp = F.log_softmax(logits[i], 0)
        num = den = 0.0
        t = target[i].flatten()
        valid = t[t != 255]
        h = torch.bincount(valid, minlength=3).float() / valid.numel()
        for pix, c in enumerate(t.tolist()):
            if c == 255:
                continue
            w = 1 + 2.0 * (1 - h[c])
            num += -w * lp[c].flatten()[pix]
            den += w
        total += num / den
    assert torch.allclose(got, torch.as_tensor(total), atol=1e-6)
    assert torch.allclose(image_weighted_ce(logits, target, 2.0, reduction="mean"), got / 2)


def test_all_ignored_image_contributes_zero():
    logits = torch.randn(1, 2, 2, 2, requires_grad=True)
    loss = image_weighted_ce(logits, torch.full((1, 2, 2), 255))
    assert float(loss) == 0.0


def test_multitask_loss_weights():
    torch.manual_seed(0)
    out = {"a": torch.randn(1, 2, 2, 2), "b": torch.randn(1, 3, 2, 2)}
    tg = {"a": torch.tensor([[[0, 1], [1, 1]]]), "b": torch.tensor([[[2, 0], [1, 255]]])}
    total, per = multitask_loss(out, tg, {"a": 0.5, "b": 2.0})
    assert torch.allclose(total, 0.5 * per["a"] + 2.0 * per["b"])
