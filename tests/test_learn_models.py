"""Architectures: registry, shapes, the paper's TCN structure, causality, width as a parameter."""

import pytest
import torch
from torch import nn

from syncsbc.learn.models import ARCHITECTURES, TCN, CausalConv1d, TemporalBlock, build_model, parameter_count

torch.set_num_threads(1)
ALL = ("tcn", "gru", "lstm", "rnn", "cnn", "transformer")


def test_registry_holds_the_six():
    assert set(ALL) <= set(ARCHITECTURES)
    with pytest.raises(KeyError, match="unknown architecture"):
        build_model("mlp")


@pytest.mark.parametrize("arch", ALL)
def test_logits_shape_and_width(arch):
    torch.manual_seed(0)
    m = build_model(arch, width=8).eval()
    assert m(torch.randn(3, 40)).shape == (3, 3)
    assert m(torch.randn(3, 40, 1)).shape == (3, 3)
    assert parameter_count(build_model(arch, width=16)) > parameter_count(m)
    assert build_model(**m.config).config == m.config


def test_tcn_matches_the_paper():
    m = build_model("tcn", width=128)
    blocks = list(m.blocks)
    assert len(blocks) == 5 and all(isinstance(b, TemporalBlock) for b in blocks)
    convs = [[c for c in b.body if isinstance(c, CausalConv1d)] for b in blocks]
    assert [c[0].dilation[0] for c in convs] == [1, 2, 4, 8, 16]
    assert all(c.kernel_size == (3,) and c.out_channels == 128 for cs in convs for c in cs)
    assert all(d.p == 0.2 for b in blocks for d in b.body if isinstance(d, nn.Dropout))
    assert isinstance(blocks[0].skip, nn.Conv1d) and blocks[0].skip.kernel_size == (1,)  # 1x1 projection 1 -> 128
    assert all(isinstance(b.skip, nn.Identity) for b in blocks[1:])
    head = list(m.head)
    assert [type(h) for h in head] == [nn.Dropout, nn.Linear, nn.ReLU, nn.Dropout, nn.Linear]
    assert head[0].p == head[3].p == 0.3 and head[1].out_features == 128 and head[4].out_features == 3


def test_tcn_blocks_are_causal():
    torch.manual_seed(0)
    m = TCN(width=8).eval()
    x = torch.randn(1, 1, 200)
    y = x.clone()
    y[..., 150:] += 5.0
    with torch.no_grad():
        a, b = m.blocks(x), m.blocks(y)
    assert torch.allclose(a[..., :150], b[..., :150])
    assert not torch.allclose(a[..., 150:], b[..., 150:])


def test_comparable_size_at_the_paper_width():
    counts = {a: parameter_count(build_model(a, width=128)) for a in ALL}
    assert counts["tcn"] == max(counts.values())
    assert min(counts.values()) * 8 > counts["tcn"]  # within one order of magnitude
