"""Datasets: an on-disk folder layout and a tiny procedural generator.

Folder layout (file stems must match across sub-folders)::

    DIR/rgb/NNNNNN.png             RGB uint8
    DIR/semantic/NNNNNN.png        uint8 class ids, 255 = ignore
    DIR/traversability/NNNNNN.png  uint8 {0, 1}, 255 = ignore

Images are scaled to [0, 1] and normalised with the ImageNet mean/std.
"""

from __future__ import annotations

import os
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
import torch

from . import IGNORE_INDEX, IMAGENET_MEAN, IMAGENET_STD

# procedural classes: name, RGB colour, traversable
PROCEDURAL_CLASSES = [
    ("road", (90, 90, 90), 1),
    ("sidewalk", (200, 170, 150), 1),
    ("terrain", (60, 160, 60), 1),
    ("building", (170, 50, 40), 0),
    ("sky", (80, 140, 230), 0),
    ("car", (230, 210, 30), 0),
]
PROCEDURAL_NUM_CLASSES = len(PROCEDURAL_CLASSES)
TRAVERSABLE_LUT = np.array([c[2] for c in PROCEDURAL_CLASSES] + [0] * (256 - len(PROCEDURAL_CLASSES)),
                           dtype=np.uint8)


def to_unit(rgb_uint8: np.ndarray) -> torch.Tensor:
    """HxWx3 uint8 -> 3xHxW float32 in [0, 1]."""
    return torch.from_numpy(np.ascontiguousarray(rgb_uint8)).permute(2, 0, 1).float() / 255.0


def normalize_unit(x: torch.Tensor) -> torch.Tensor:
    """3xHxW in [0, 1] -> ImageNet-normalised."""
    mean = torch.tensor(IMAGENET_MEAN)[:, None, None]
    std = torch.tensor(IMAGENET_STD)[:, None, None]
    return (x - mean) / std


def semantic_to_traversability(sem: np.ndarray) -> np.ndarray:
    trav = TRAVERSABLE_LUT[sem]
    trav[sem == IGNORE_INDEX] = IGNORE_INDEX
    return trav


def make_procedural_sample(rng: np.random.Generator, height: int = 64, width: int = 64,
                           noise: float = 12.0) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One synthetic street-like scene: sky above a random horizon, terrain
    below it, a road band with sidewalks, buildings on the horizon, cars (discs)
    on the road, and a small ignore (255) patch.  Traversability is derived
    from the semantic labels (road, sidewalk, terrain -> 1)."""
    h, w = height, width
    sem = np.full((h, w), 2, dtype=np.uint8)  # terrain
    horizon = int(rng.integers(h // 4, h // 2))
    sem[:horizon] = 4  # sky
    yy, xx = np.mgrid[0:h, 0:w]
    # road: a trapezoid widening towards the bottom
    centre = rng.uniform(0.3, 0.7) * w
    t = np.clip((yy - horizon) / max(1, h - horizon), 0, 1)
    half = 2 + t * rng.uniform(0.25, 0.45) * w
    road = (yy >= horizon) & (np.abs(xx - centre) < half)
    side = (yy >= horizon) & (np.abs(xx - centre) < half + 2 + 4 * t) & ~road
    sem[side] = 1
    sem[road] = 0
    # buildings standing on the horizon
    for _ in range(int(rng.integers(1, 4))):
        bw, bh = int(rng.integers(w // 8, w // 3)), int(rng.integers(h // 8, h // 3))
        x0 = int(rng.integers(0, w - bw))
        y1 = horizon + int(rng.integers(0, max(1, h // 10)))
        sem[max(0, y1 - bh):y1, x0:x0 + bw] = 3
    # cars on the road
    for _ in range(int(rng.integers(0, 3))):
        cy = int(rng.integers(horizon + 2, h))
        rows = np.nonzero(road[cy])[0]
        if rows.size == 0:
            continue
        cx = int(rng.choice(rows))
        r = 2 + (cy - horizon) * rng.uniform(0.05, 0.15)
        sem[(yy - cy) ** 2 + (xx - cx) ** 2 < r * r] = 5
    colours = np.array([c[1] for c in PROCEDURAL_CLASSES], dtype=np.float32)
    rgb = colours[sem] + rng.normal(0.0, noise, size=(h, w, 3))
    # ignore patch (unknown content)
    ph, pw = int(rng.integers(2, h // 8 + 3)), int(rng.integers(2, w // 8 + 3))
    py, px = int(rng.integers(0, h - ph)), int(rng.integers(0, w - pw))
    rgb[py:py + ph, px:px + pw] = rng.uniform(0, 255, size=(ph, pw, 3))
    sem[py:py + ph, px:px + pw] = IGNORE_INDEX
    rgb = np.clip(rgb, 0, 255).astype(np.uint8)
    return rgb, sem, semantic_to_traversability(sem)


class ProceduralDataset(torch.utils.data.Dataset):
    """Deterministic synthetic dataset (sample i depends only on seed and i)."""

    num_classes = {"semantic": PROCEDURAL_NUM_CLASSES, "traversability": 2}

    def __init__(self, n: int = 16, height: int = 64, width: int = 64, seed: int = 0):
        self.n, self.height, self.width, self.seed = n, height, width, seed

    def __len__(self) -> int:
        return self.n

    def raw(self, i: int):
        rng = np.random.default_rng([self.seed, i])
        return make_procedural_sample(rng, self.height, self.width)

    def unit(self, i: int):
        """Sample ``i`` with its image in [0, 1] (before normalisation, for augmentation)."""
        rgb, sem, trav = self.raw(i)
        return to_unit(rgb), {"semantic": torch.from_numpy(sem.astype(np.int64)),
                              "traversability": torch.from_numpy(trav.astype(np.int64))}

    def __getitem__(self, i: int):
        x, targets = self.unit(i)
        return normalize_unit(x), targets


def write_procedural_folder(root: str, n: int = 8, height: int = 64, width: int = 64,
                            seed: int = 0) -> str:
    """Write a ProceduralDataset in the folder layout (needs Pillow)."""
    from PIL import Image

    ds = ProceduralDataset(n, height, width, seed)
    for sub in ("rgb", "semantic", "traversability"):
        os.makedirs(os.path.join(root, sub), exist_ok=True)
    for i in range(n):
        rgb, sem, trav = ds.raw(i)
        name = f"{i:06d}.png"
        Image.fromarray(rgb, "RGB").save(os.path.join(root, "rgb", name))
        Image.fromarray(sem, "L").save(os.path.join(root, "semantic", name))
        Image.fromarray(trav, "L").save(os.path.join(root, "traversability", name))
    return root


class FolderDataset(torch.utils.data.Dataset):
    """The samples of one folder, or of several one after the other (several worlds)."""

    def __init__(self, root, tasks: Sequence[str] = ("semantic", "traversability")):
        roots = [root] if isinstance(root, str) else list(root)
        self.tasks = list(tasks)
        self.names: List[Tuple[str, str]] = []
        for r in roots:
            rgb_dir = os.path.join(r, "rgb")
            if not os.path.isdir(rgb_dir):
                raise FileNotFoundError(f"{rgb_dir} does not exist")
            names = sorted(f for f in os.listdir(rgb_dir) if f.endswith(".png"))
            for t in self.tasks:
                missing = [n for n in names if not os.path.exists(os.path.join(r, t, n))]
                if missing:
                    raise FileNotFoundError(f"{len(missing)} label files missing in {r}/{t}/, e.g. {missing[0]}")
            self.names.extend((r, n) for n in names)

    def __len__(self) -> int:
        return len(self.names)

    def _load(self, sub: str, at: Tuple[str, str], mode: str) -> np.ndarray:
        from PIL import Image

        with Image.open(os.path.join(at[0], sub, at[1])) as im:
            return np.array(im.convert(mode))

    def unit(self, i: int):
        """Sample ``i`` with its image in [0, 1] (before normalisation, for augmentation)."""
        at = self.names[i]
        rgb = self._load("rgb", at, "RGB")
        targets: Dict[str, torch.Tensor] = {}
        for t in self.tasks:
            lab = self._load(t, at, "L")
            if lab.shape != rgb.shape[:2]:
                raise ValueError(f"{at[0]}/{t}/{at[1]}: label size {lab.shape} != image size {rgb.shape[:2]}")
            targets[t] = torch.from_numpy(lab.astype(np.int64))
        return to_unit(rgb), targets

    def __getitem__(self, i: int):
        x, targets = self.unit(i)
        return normalize_unit(x), targets

    def infer_num_classes(self) -> Dict[str, int]:
        """Largest non-ignore label + 1 per task (traversability at least 2)."""
        out = {}
        for t in self.tasks:
            mx = 0
            for n in self.names:
                lab = self._load(t, n, "L")
                v = lab[lab != IGNORE_INDEX]
                if v.size:
                    mx = max(mx, int(v.max()))
            out[t] = max(mx + 1, 2)
        return out


def collate(batch):
    images = torch.stack([b[0] for b in batch])
    tasks = batch[0][1].keys()
    return images, {t: torch.stack([b[1][t] for b in batch]) for t in tasks}
