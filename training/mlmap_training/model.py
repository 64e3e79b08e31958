"""Multitask segmentation network with task-specific attention.

Architecture (paper, "Unified Segmentation Model for Multilayer Mapping via
Multitask Learning"; reference network described in spec §5):

* shared, pre-activation residual encoder (stem conv, four stages of basic
  residual blocks with output stride 8, then ``n_bottleneck`` dilated
  bottleneck blocks);
* in the bottleneck blocks, per task: BN+ReLU after conv1 and after conv2, a
  bias-free 1x1 *residual adapter* in parallel with the shared 3x3 conv2
  (``RA_k(x) + F(x)``), and a *squeeze-and-excitation* block after conv3;
* on every other residual block, per task, an *attention mask*
  ``AM_k(x) = sigmoid(BN(conv1x1(x)))`` multiplied element-wise with the
  block's shared output (``AM_k(x) * F(x)``);
* one DeepLabv3+-style decoder per task (ASPP with image pooling + 1x1 +
  three atrous branches, stride-2 skip connection, bilinear upsampling with
  ``align_corners=True``).

Variants (ablation study): ``stl`` (an independent network per task),
``mtl_baseline`` (shared encoder, no attention, per-task decoders),
``mtl_attention`` (full model).  ``freeze_shared=True`` fixes every shared
parameter (and the running statistics of shared batch norms), which with
``mtl_baseline`` is the paper's "MTL w/o attentions, fixed".
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple, Union

import torch
import torch.nn as nn
import torch.nn.functional as F

from . import DEFAULT_TASKS

VARIANTS = ("stl", "mtl_baseline", "mtl_attention")


class PerTask(nn.ModuleDict):
    """A ModuleDict keyed by task name; everything inside it is task-specific."""


def _bn(c: int) -> nn.BatchNorm2d:
    return nn.BatchNorm2d(c)


def _upsample(x: torch.Tensor, like: torch.Tensor) -> torch.Tensor:
    return F.interpolate(x, size=like.shape[-2:], mode="bilinear", align_corners=True)


class SqueezeExcitation(nn.Module):
    """Global average pool -> FC C->C/r -> ReLU -> FC -> sigmoid -> channel scale."""

    def __init__(self, channels: int, reduction: int = 16):
        super().__init__()
        hidden = max(1, channels // reduction)
        self.fc1 = nn.Linear(channels, hidden)
        self.fc2 = nn.Linear(hidden, channels)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        s = x.mean(dim=(2, 3))
        s = torch.sigmoid(self.fc2(F.relu(self.fc1(s))))
        return x * s[:, :, None, None]


class AttentionMask(nn.Module):
    """1x1 conv + BN + sigmoid: an element-wise mask in [0, 1]."""

    def __init__(self, cin: int, cout: int, stride: int = 1):
        super().__init__()
        self.conv = nn.Conv2d(cin, cout, 1, stride=stride, bias=False)
        self.bn = _bn(cout)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.sigmoid(self.bn(self.conv(x)))


class BasicBlock(nn.Module):
    """Pre-activation residual block (BN+ReLU -> 3x3 -> BN+ReLU -> 3x3) with
    optional per-task attention masks applied to the block output."""

    def __init__(self, cin: int, cout: int, stride: int = 1, dilation: int = 1,
                 tasks: Sequence[str] = (), attention: bool = False):
        super().__init__()
        self.bn1 = _bn(cin)
        self.conv1 = nn.Conv2d(cin, cout, 3, stride=stride, padding=dilation,
                               dilation=dilation, bias=False)
        self.bn2 = _bn(cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, padding=dilation, dilation=dilation, bias=False)
        self.proj = (nn.Conv2d(cin, cout, 1, stride=stride, bias=False)
                     if (stride != 1 or cin != cout) else None)
        self.am = (PerTask({t: AttentionMask(cin, cout, stride) for t in tasks})
                   if attention else None)

    def forward(self, x: torch.Tensor, task: Optional[str] = None) -> torch.Tensor:
        y = F.relu(self.bn1(x))
        shortcut = self.proj(y) if self.proj is not None else x
        h = self.conv2(F.relu(self.bn2(self.conv1(y))))
        out = h + shortcut
        if self.am is not None:
            out = self.am[task](x) * out
        return out


class BottleneckBlock(nn.Module):
    """Pre-activation bottleneck block (1x1 -> 3x3 dilated -> 1x1).

    With ``task_specific=True``: per-task BN+ReLU after conv1 and conv2, a
    per-task bias-free 1x1 residual adapter parallel to conv2, and a per-task
    SE block after conv3.  The input BN (bn1) and the convolutions are shared.
    """

    def __init__(self, cin: int, channels: Tuple[int, int, int], dilation: int = 1,
                 tasks: Sequence[str] = (), task_specific: bool = False,
                 se_reduction: int = 16):
        super().__init__()
        c1, c2, c3 = channels
        self.task_specific = task_specific
        self.bn1 = _bn(cin)
        self.conv1 = nn.Conv2d(cin, c1, 1, bias=False)
        self.conv2 = nn.Conv2d(c1, c2, 3, padding=dilation, dilation=dilation, bias=False)
        self.conv3 = nn.Conv2d(c2, c3, 1, bias=False)
        self.proj = nn.Conv2d(cin, c3, 1, bias=False) if cin != c3 else None
        if task_specific:
            self.bn2 = PerTask({t: _bn(c1) for t in tasks})
            self.bn3 = PerTask({t: _bn(c2) for t in tasks})
            self.adapter = PerTask({t: nn.Conv2d(c1, c2, 1, bias=False) for t in tasks})
            self.se = PerTask({t: SqueezeExcitation(c3, se_reduction) for t in tasks})
        else:
            self.bn2 = _bn(c1)
            self.bn3 = _bn(c2)
            self.adapter = None
            self.se = None

    def forward(self, x: torch.Tensor, task: Optional[str] = None) -> torch.Tensor:
        y = F.relu(self.bn1(x))
        shortcut = self.proj(y) if self.proj is not None else x
        h = self.conv1(y)
        if self.task_specific:
            h = F.relu(self.bn2[task](h))
            h = self.conv2(h) + self.adapter[task](h)
            h = F.relu(self.bn3[task](h))
            h = self.se[task](self.conv3(h))
        else:
            h = F.relu(self.bn2(h))
            h = F.relu(self.bn3(self.conv2(h)))
            h = self.conv3(h)
        return h + shortcut


def _depths(depth: Union[int, Sequence[int]]) -> Tuple[int, int, int, int]:
    if isinstance(depth, int):
        return (depth,) * 4
    d = tuple(int(v) for v in depth)
    if len(d) != 4:
        raise ValueError("depth must be an int or 4 ints (blocks per stage)")
    return d  # type: ignore[return-value]


class Encoder(nn.Module):
    """Shared residual encoder; returns (features at stride 8, skip at stride 2)
    for each task."""

    def __init__(self, tasks: Sequence[str], width: int, depth, n_bottleneck: int,
                 attention: bool, se_reduction: int):
        super().__init__()
        self.tasks = list(tasks)
        self.attention = attention
        d = _depths(depth)
        w = width
        self.stem = nn.Conv2d(3, w, 3, padding=1, bias=False)
        self.pool = nn.MaxPool2d(3, stride=2, padding=1)
        specs = [  # (out channels, first stride, dilation)
            (2 * w, 1, 1),   # stage2, stride 2 (after pool) -> skip
            (4 * w, 1, 1),   # stage3, stride 4 (after pool)
            (8 * w, 2, 1),   # stage4, stride 8
            (16 * w, 1, 2),  # stage5, dilation 2
        ]
        self.stages = nn.ModuleList()
        cin = w
        for (cout, stride, dil), n in zip(specs, d):
            blocks = nn.ModuleList()
            for i in range(n):
                blocks.append(BasicBlock(cin, cout, stride if i == 0 else 1, dil,
                                         tasks, attention))
                cin = cout
            self.stages.append(blocks)
        self.bottlenecks = nn.ModuleList()
        base = 16 * w
        for _ in range(n_bottleneck):
            ch = (base // 2, base, 2 * base)
            self.bottlenecks.append(BottleneckBlock(cin, ch, 4, tasks, attention, se_reduction))
            cin = 2 * base
            base *= 2
        self.out_channels = cin
        self.skip_channels = 2 * w
        self.bn_out = PerTask({t: _bn(cin) for t in tasks}) if attention else _bn(cin)

    def _run(self, x: torch.Tensor, task: Optional[str]):
        x = self.stem(x)
        skip = x
        for i, blocks in enumerate(self.stages):
            if i in (0, 1):
                x = self.pool(x)
            for b in blocks:
                x = b(x, task)
            if i == 0:
                skip = x
        for b in self.bottlenecks:
            x = b(x, task)
        bn = self.bn_out[task] if self.attention else self.bn_out
        return F.relu(bn(x)), skip

    def forward(self, x: torch.Tensor) -> Dict[str, Tuple[torch.Tensor, torch.Tensor]]:
        if self.attention:
            return {t: self._run(x, t) for t in self.tasks}
        shared = self._run(x, None)
        return {t: shared for t in self.tasks}


class ASPP(nn.Module):
    """Image pooling + 1x1 + atrous 3x3 branches (BN+ReLU each), concatenated."""

    def __init__(self, cin: int, ch: int, rates: Sequence[int]):
        super().__init__()
        self.pool_conv = nn.Sequential(nn.Conv2d(cin, ch, 1, bias=False), _bn(ch), nn.ReLU())
        branches = [nn.Sequential(nn.Conv2d(cin, ch, 1, bias=False), _bn(ch), nn.ReLU())]
        for r in rates:
            branches.append(nn.Sequential(
                nn.Conv2d(cin, ch, 3, padding=r, dilation=r, bias=False), _bn(ch), nn.ReLU()))
        self.branches = nn.ModuleList(branches)
        self.out_channels = ch * (len(rates) + 2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        pooled = self.pool_conv(F.adaptive_avg_pool2d(x, 1))
        outs = [_upsample(pooled, x)] + [b(x) for b in self.branches]
        return torch.cat(outs, dim=1)


class Decoder(nn.Module):
    """DeepLabv3+-style decoder for one task."""

    def __init__(self, cin: int, skip_in: int, num_classes: int, aspp_channels: int,
                 skip_channels: int, rates: Sequence[int]):
        super().__init__()
        self.aspp = ASPP(cin, aspp_channels, rates)
        self.bot_aspp = nn.Conv2d(self.aspp.out_channels, aspp_channels, 1, bias=False)
        self.bot_skip = nn.Conv2d(skip_in, skip_channels, 1, bias=False)
        c = aspp_channels
        self.final = nn.Sequential(
            nn.Conv2d(c + skip_channels, c, 3, padding=1, bias=False), _bn(c), nn.ReLU(),
            nn.Conv2d(c, c, 3, padding=1, bias=False), _bn(c), nn.ReLU(),
            nn.Conv2d(c, num_classes, 1, bias=False),
        )

    def forward(self, feat: torch.Tensor, skip: torch.Tensor, image: torch.Tensor) -> torch.Tensor:
        x = self.bot_aspp(self.aspp(feat))
        x = torch.cat([_upsample(x, skip), self.bot_skip(skip)], dim=1)
        return _upsample(self.final(x), image)


@dataclass
class ModelConfig:
    tasks: Dict[str, int] = field(default_factory=lambda: dict(DEFAULT_TASKS))
    variant: str = "mtl_attention"
    width: int = 8                     # stem channels; stages use 2w,4w,8w,16w
    depth: Union[int, List[int]] = 1   # residual blocks per stage (int or 4 ints)
    n_bottleneck: int = 2              # task-specific bottleneck blocks (mod6, mod7)
    aspp_channels: int = 32
    skip_channels: int = 12
    aspp_rates: List[int] = field(default_factory=lambda: [2, 4, 6])
    se_reduction: int = 16
    freeze_shared: bool = False

    @staticmethod
    def preset(name: str, **kw) -> "ModelConfig":
        presets = {
            # trains on CPU in seconds on 64x64 images
            "tiny": dict(width=8, depth=1, aspp_channels=32, skip_channels=12,
                         aspp_rates=[2, 4, 6]),
            "small": dict(width=16, depth=[2, 2, 2, 2], aspp_channels=64,
                          skip_channels=24, aspp_rates=[6, 12, 18]),
            # WideResNet38-like widths (stem 64, stages 128/256/512/1024, bottlenecks
            # 512/1024/2048 and 1024/2048/4096), decoder as the reference
            "wrn38": dict(width=64, depth=[3, 3, 6, 3], aspp_channels=256,
                          skip_channels=48, aspp_rates=[12, 24, 36]),
        }
        cfg = dict(presets[name])
        cfg.update(kw)
        return ModelConfig(**cfg)

    def to_dict(self) -> dict:
        return asdict(self)


class MTLNet(nn.Module):
    """Shared encoder (optionally with task-specific attention) + per-task decoders."""

    def __init__(self, tasks: Dict[str, int], width=8, depth=1, n_bottleneck=2,
                 attention=True, aspp_channels=32, skip_channels=12,
                 aspp_rates=(2, 4, 6), se_reduction=16):
        super().__init__()
        self.tasks = list(tasks)
        self.encoder = Encoder(self.tasks, width, depth, n_bottleneck, attention, se_reduction)
        self.decoders = PerTask({
            t: Decoder(self.encoder.out_channels, self.encoder.skip_channels, n,
                       aspp_channels, skip_channels, aspp_rates)
            for t, n in tasks.items()})

    def forward(self, x: torch.Tensor) -> Dict[str, torch.Tensor]:
        feats = self.encoder(x)
        return {t: self.decoders[t](*feats[t], x) for t in self.tasks}


class STLNet(nn.Module):
    """One independent single-task network per task (same architecture,
    no attention modules); same forward interface as MTLNet."""

    def __init__(self, tasks: Dict[str, int], **kw):
        super().__init__()
        kw["attention"] = False
        self.tasks = list(tasks)
        self.nets = PerTask({t: MTLNet({t: n}, **kw) for t, n in tasks.items()})

    def forward(self, x: torch.Tensor) -> Dict[str, torch.Tensor]:
        return {t: self.nets[t](x)[t] for t in self.tasks}


class SegmentationModel(nn.Module):
    """Wrapper built from a ModelConfig; handles ``freeze_shared``."""

    def __init__(self, config: Optional[ModelConfig] = None, **overrides):
        super().__init__()
        config = config or ModelConfig()
        if overrides:
            d = config.to_dict()
            d.update(overrides)
            config = ModelConfig(**d)
        if config.variant not in VARIANTS:
            raise ValueError(f"variant must be one of {VARIANTS}, got {config.variant!r}")
        self.config = config
        kw = dict(width=config.width, depth=config.depth, n_bottleneck=config.n_bottleneck,
                  aspp_channels=config.aspp_channels, skip_channels=config.skip_channels,
                  aspp_rates=tuple(config.aspp_rates), se_reduction=config.se_reduction)
        if config.variant == "stl":
            self.net: nn.Module = STLNet(config.tasks, **kw)
        else:
            self.net = MTLNet(config.tasks, attention=config.variant == "mtl_attention", **kw)
        self.tasks = list(config.tasks)
        if config.freeze_shared:
            for p in self.shared_parameters():
                p.requires_grad_(False)

    # -- parameter bookkeeping -------------------------------------------------
    def _task_specific_ids(self) -> set:
        ids = set()
        for m in self.modules():
            if isinstance(m, PerTask):
                ids.update(id(p) for p in m.parameters())
        return ids

    def named_shared_parameters(self):
        ids = self._task_specific_ids()
        return [(n, p) for n, p in self.named_parameters() if id(p) not in ids]

    def shared_parameters(self) -> List[nn.Parameter]:
        return [p for _, p in self.named_shared_parameters()]

    def task_specific_parameters(self) -> List[nn.Parameter]:
        ids = self._task_specific_ids()
        return [p for p in self.parameters() if id(p) in ids]

    def _shared_bn_modules(self) -> List[nn.Module]:
        inside = set()
        for m in self.modules():
            if isinstance(m, PerTask):
                inside.update(id(s) for s in m.modules())
        return [m for m in self.modules()
                if isinstance(m, nn.modules.batchnorm._BatchNorm) and id(m) not in inside]

    def train(self, mode: bool = True):
        super().train(mode)
        if mode and self.config.freeze_shared:
            # fixed shared parameters also means fixed running statistics
            for m in self._shared_bn_modules():
                m.eval()
        return self

    def forward(self, x: torch.Tensor) -> Dict[str, torch.Tensor]:
        return self.net(x)


def build_model(variant: str = "mtl_attention", preset: str = "tiny", **kw) -> SegmentationModel:
    return SegmentationModel(ModelConfig.preset(preset, variant=variant, **kw))
