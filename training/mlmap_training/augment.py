"""Seeded training augmentation: flips, crops, colour jitter and noise.

Applied to one sample at a time, on the image in [0, 1] before the ImageNet
normalisation, with the labels moved alike (nearest neighbour, so class ids
and the ignore value 255 stay intact). A crop is resized back to the input
size, so the samples of a batch keep one size. Every draw comes from the
``torch.Generator`` passed in: the same seed gives the same augmented stream.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Tuple

import torch
import torch.nn.functional as F


@dataclass
class AugmentConfig:
    flip: float = 0.5            # probability of a left-right flip
    min_crop: float = 0.7        # smallest crop side, as a fraction of the image side
    brightness: float = 0.3      # factor drawn from [1 - b, 1 + b]
    contrast: float = 0.3        # the same, about the image mean
    saturation: float = 0.3      # the same, about the grey value
    noise: float = 0.03          # std of Gaussian pixel noise drawn from [0, noise]


def _uniform(gen: torch.Generator, lo: float, hi: float) -> float:
    return lo + (hi - lo) * float(torch.rand((), generator=gen))


def augment(image: torch.Tensor, targets: Dict[str, torch.Tensor], gen: torch.Generator,
            cfg: AugmentConfig = AugmentConfig()) -> Tuple[torch.Tensor, Dict[str, torch.Tensor]]:
    """One augmented copy of ``image`` (3×H×W in [0, 1]) and its ``targets`` (H×W class ids)."""
    _, h, w = image.shape
    if float(torch.rand((), generator=gen)) < cfg.flip:
        image = image.flip(-1)
        targets = {t: v.flip(-1) for t, v in targets.items()}
    side = _uniform(gen, cfg.min_crop, 1.0)
    ch, cw = max(1, round(h * side)), max(1, round(w * side))
    y0 = int(torch.randint(0, h - ch + 1, (), generator=gen))
    x0 = int(torch.randint(0, w - cw + 1, (), generator=gen))
    if (ch, cw) != (h, w):
        crop = image[:, y0:y0 + ch, x0:x0 + cw][None]
        image = F.interpolate(crop, size=(h, w), mode="bilinear", align_corners=False)[0]
        targets = {t: F.interpolate(v[y0:y0 + ch, x0:x0 + cw][None, None].float(), size=(h, w),
                                    mode="nearest")[0, 0].long() for t, v in targets.items()}
    image = image * _uniform(gen, 1 - cfg.brightness, 1 + cfg.brightness)
    mean = image.mean()
    image = (image - mean) * _uniform(gen, 1 - cfg.contrast, 1 + cfg.contrast) + mean
    grey = image.mean(0, keepdim=True)
    image = (image - grey) * _uniform(gen, 1 - cfg.saturation, 1 + cfg.saturation) + grey
    sigma = _uniform(gen, 0.0, cfg.noise)
    image = image + sigma * torch.randn(image.shape, generator=gen)
    return image.clamp(0.0, 1.0), targets
