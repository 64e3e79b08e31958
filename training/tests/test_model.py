import pytest
import torch

from mlmap_training.data import ProceduralDataset, collate
from mlmap_training.loss import multitask_loss
from mlmap_training.model import (AttentionMask, BottleneckBlock, ModelConfig, PerTask,
                                  SegmentationModel, VARIANTS)
from mlmap_training.train import TrainConfig, seed_everything, train

TASKS = {"semantic": 6, "traversability": 2}


def small(variant, **kw):
    seed_everything(0)
    return SegmentationModel(ModelConfig.preset("tiny", variant=variant, width=4, **kw))


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("size", [(64, 64), (40, 56)])
def test_output_shapes(variant, size):
    m = small(variant).eval()
    with torch.no_grad():
        out = m(torch.randn(2, 3, *size))
    assert set(out) == set(TASKS)
    for t, n in TASKS.items():
        assert out[t].shape == (2, n, *size)


def test_k_task_heads():
    tasks = {"semantic": 5, "traversability": 2, "terrain": 3}
    for v in VARIANTS:
        m = small(v, tasks=tasks).eval()
        with torch.no_grad():
            out = m(torch.randn(1, 3, 32, 32))
        assert {t: o.shape[1] for t, o in out.items()} == tasks


def test_variant_structure():
    att = small("mtl_attention")
    base = small("mtl_baseline")
    stl = small("stl")
    assert any(isinstance(x, AttentionMask) for x in att.modules())
    assert not any(isinstance(x, AttentionMask) for x in base.modules())
    assert not any(isinstance(x, AttentionMask) for x in stl.modules())
    bneck = [b for b in att.modules() if isinstance(b, BottleneckBlock)]
    assert len(bneck) == 2 and all(b.task_specific for b in bneck)
    assert all(not b.task_specific for b in base.modules() if isinstance(b, BottleneckBlock))
    # STL: independent encoders, nothing shared
    assert stl.shared_parameters() == []
    assert stl.net.nets["semantic"].encoder is not stl.net.nets["traversability"].encoder
    # baseline: one shared encoder, per-task decoders
    assert len(base.shared_parameters()) > 0
    assert base.net.decoders["semantic"] is not base.net.decoders["traversability"]
    n_att = sum(p.numel() for p in att.parameters())
    n_base = sum(p.numel() for p in base.parameters())
    assert n_att > n_base


def _per_task_groups(model):
    """(kind, PerTask dict) for all task-specific modules inside the encoder."""
    groups = []
    for name, mod in model.net.encoder.named_modules():
        if isinstance(mod, PerTask):
            kind = name.split(".")[-1]  # am / bn2 / bn3 / adapter / se / bn_out
            groups.append((kind, mod))
    return groups


def test_attention_modules_are_per_task():
    m = small("mtl_attention")
    groups = _per_task_groups(m)
    kinds = {k for k, _ in groups}
    assert {"am", "bn2", "bn3", "adapter", "se"} <= kinds
    for _, g in groups:
        a, b = g["semantic"], g["traversability"]
        assert a is not b
        assert all(pa is not pb for pa, pb in zip(a.parameters(), b.parameters()))
        # make both tasks start identical so that any difference comes from training
        b.load_state_dict(a.state_dict())
    ds = ProceduralDataset(4, 32, 32, seed=1)
    images, targets = collate([ds[i] for i in range(4)])
    opt = torch.optim.SGD(m.parameters(), lr=0.05, momentum=0.9)
    m.train()
    loss, _ = multitask_loss(m(images), targets)
    opt.zero_grad()
    loss.backward()
    opt.step()
    differing = set()
    for kind, g in groups:
        pa = torch.cat([p.detach().flatten() for p in g["semantic"].parameters()])
        pb = torch.cat([p.detach().flatten() for p in g["traversability"].parameters()])
        if not torch.allclose(pa, pb):
            differing.add(kind)
    assert {"am", "bn2", "bn3", "adapter", "se"} <= differing


def test_freeze_shared_keeps_shared_parameters():
    for variant in ("mtl_baseline", "mtl_attention"):
        m = small(variant, freeze_shared=True)
        shared = {n: p.detach().clone() for n, p in m.named_shared_parameters()}
        assert shared and all(not p.requires_grad for _, p in m.named_shared_parameters())
        shared_bn = [x for x in m._shared_bn_modules()]
        bn_stats = [x.running_mean.clone() for x in shared_bn]
        task_before = [p.detach().clone() for p in m.task_specific_parameters()]
        train(m, ProceduralDataset(4, 32, 32), TrainConfig(iterations=2, batch_size=2, lr=0.01))
        for n, p in m.named_shared_parameters():
            assert torch.equal(p, shared[n]), n
        for x, s in zip(shared_bn, bn_stats):
            assert torch.equal(x.running_mean, s)
        changed = sum(not torch.equal(a, b) for a, b in zip(task_before, m.task_specific_parameters()))
        assert changed > 0


def test_training_lowers_both_losses():
    m = small("mtl_attention")
    hist = train(m, ProceduralDataset(8, 32, 32), TrainConfig(iterations=25, batch_size=4, lr=0.01))
    for t in TASKS:
        first = sum(h[t] for h in hist[:3]) / 3
        last = sum(h[t] for h in hist[-3:]) / 3
        assert last < 0.7 * first, (t, first, last)


def test_seeded_runs_reproduce():
    def run():
        m = small("mtl_attention")
        return [h["total"] for h in train(m, ProceduralDataset(6, 32, 32, seed=3),
                                           TrainConfig(iterations=4, batch_size=2, lr=0.01, seed=7))]
    a, b = run(), run()
    assert a == b
