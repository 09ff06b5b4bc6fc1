"""The SBC network architectures, in a registry by name.

Every model maps a batch of normalised ToF windows ``(B, T)`` (or ``(B, T, C)`` for ``in_channels`` C)
to class logits ``(B, n_classes)``; the softmax is applied by the caller. ``width`` sets the channels /
hidden size / model dimension of each architecture, so that at one width they have comparable size
(:func:`parameter_count`; the table in docs/classifier.md). The paper's TCN is :class:`TCN`.
"""

from __future__ import annotations

import math
from typing import Any, Callable

import torch
from torch import nn

#: name -> model class; each class's ``__init__`` takes ``width``, ``n_classes``, ``in_channels`` and extras.
ARCHITECTURES: dict[str, type[nn.Module]] = {}


def register(name: str) -> Callable[[type[nn.Module]], type[nn.Module]]:
    """Class decorator adding an architecture to :data:`ARCHITECTURES` under ``name``."""

    def deco(cls: type[nn.Module]) -> type[nn.Module]:
        ARCHITECTURES[name] = cls
        cls.arch = name
        return cls

    return deco


def build_model(arch: str, *, width: int = 128, n_classes: int = 3, in_channels: int = 1, **extra: Any) -> nn.Module:
    """Instantiate an architecture by name; ``model.config`` rebuilds it via ``build_model(**config)``."""
    if arch not in ARCHITECTURES:
        raise KeyError(f"unknown architecture {arch!r}; known: {', '.join(ARCHITECTURES)}")
    model = ARCHITECTURES[arch](width=width, n_classes=n_classes, in_channels=in_channels, **extra)
    model.config = {"arch": arch, "width": width, "n_classes": n_classes, "in_channels": in_channels, **extra}
    return model


def parameter_count(model: nn.Module) -> int:
    """Number of trainable parameters."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)


def _channels_last(x: torch.Tensor) -> torch.Tensor:
    """``(B, T)`` or ``(B, T, C)`` -> ``(B, T, C)``."""
    return x.unsqueeze(-1) if x.dim() == 2 else x


class Head(nn.Sequential):
    """The paper's head on pooled features: dropout 0.3, Dense(hidden, ReLU), dropout 0.3, Dense(n_classes)."""

    def __init__(self, width: int, n_classes: int, hidden: int | None = None, dropout: float = 0.3):
        hidden = hidden or width
        super().__init__(
            nn.Dropout(dropout), nn.Linear(width, hidden), nn.ReLU(), nn.Dropout(dropout), nn.Linear(hidden, n_classes)
        )


class CausalConv1d(nn.Conv1d):
    """Conv1d padded on the left only, so output t sees inputs up to t."""

    def __init__(self, cin: int, cout: int, kernel: int, dilation: int):
        super().__init__(cin, cout, kernel, dilation=dilation)
        self.left = (kernel - 1) * dilation

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return super().forward(nn.functional.pad(x, (self.left, 0)))


class TemporalBlock(nn.Module):
    """Two causal dilated convolutions with ReLU and dropout, plus a (1x1-projected when needed) residual."""

    def __init__(self, cin: int, cout: int, kernel: int, dilation: int, dropout: float):
        super().__init__()
        self.body = nn.Sequential(
            CausalConv1d(cin, cout, kernel, dilation), nn.ReLU(), nn.Dropout(dropout),
            CausalConv1d(cout, cout, kernel, dilation), nn.ReLU(), nn.Dropout(dropout),
        )
        self.skip = nn.Conv1d(cin, cout, 1) if cin != cout else nn.Identity()

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.relu(self.body(x) + self.skip(x))


#: How the TCN pools its last block over a window: every position, or only those whose receptive field
#: lies inside the window (the last ``T - R + 1``), which makes streamed predictions exact with no prefix.
TCN_POOLS = ("all", "valid")


@register("tcn")
class TCN(nn.Module):
    """The paper's TCN: residual causal blocks (dilations 1..16, kernel 3, dropout 0.2), average pool, head.

    ``pool="all"`` (the paper's, the default) averages the last block over every window position;
    ``"valid"`` over the positions ``t >= R - 1`` only (``R`` = :attr:`receptive_field`, 125 samples for
    kernel 3 and dilations 1..16), which never see the convolutions' left zero padding; a window must then
    be at least ``R`` samples long."""

    def __init__(self, width: int = 128, n_classes: int = 3, in_channels: int = 1, kernel: int = 3,
                 dilations: tuple[int, ...] = (1, 2, 4, 8, 16), dropout: float = 0.2, pool: str = "all"):
        super().__init__()
        if pool not in TCN_POOLS:
            raise ValueError(f"TCN pool must be one of {', '.join(TCN_POOLS)}, not {pool!r}")
        chans = [in_channels] + [width] * len(dilations)
        self.blocks = nn.Sequential(
            *(TemporalBlock(chans[i], chans[i + 1], kernel, d, dropout) for i, d in enumerate(dilations))
        )
        self.head = Head(width, n_classes)
        self.pool = pool
        self.receptive_field = 1 + 2 * (kernel - 1) * sum(dilations)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = self.blocks(_channels_last(x).transpose(1, 2))
        if self.pool == "valid":
            if h.shape[2] < self.receptive_field:
                raise ValueError(f"valid pooling needs windows of at least {self.receptive_field} samples, "
                                 f"got {h.shape[2]}")
            h = h[:, :, self.receptive_field - 1:]
        return self.head(h.mean(dim=2))


@register("cnn")
class CNN1D(nn.Module):
    """A plain 1-D CNN: ``layers`` x (Conv1d kernel 7, ReLU, max-pool 2), average pool, head."""

    def __init__(self, width: int = 128, n_classes: int = 3, in_channels: int = 1, layers: int = 4, kernel: int = 7):
        super().__init__()
        mods: list[nn.Module] = []
        cin = in_channels
        for _ in range(layers):
            mods += [nn.Conv1d(cin, width, kernel, padding=kernel // 2), nn.ReLU(), nn.MaxPool1d(2, ceil_mode=True)]
            cin = width
        self.features = nn.Sequential(*mods)
        self.head = Head(width, n_classes)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.features(_channels_last(x).transpose(1, 2)).mean(dim=2))


class _Recurrent(nn.Module):
    """A stacked recurrent network; the last time step's top-layer output feeds the head."""

    cell: type[nn.Module] = nn.GRU

    def __init__(self, width: int = 128, n_classes: int = 3, in_channels: int = 1, layers: int = 2,
                 dropout: float = 0.2):
        super().__init__()
        self.rnn = self.cell(in_channels, width, num_layers=layers, batch_first=True,
                             dropout=dropout if layers > 1 else 0.0)
        self.head = Head(width, n_classes)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out, _ = self.rnn(_channels_last(x))
        return self.head(out[:, -1])


@register("gru")
class GRU(_Recurrent):
    """Stacked GRU baseline."""

    cell = nn.GRU


@register("lstm")
class LSTM(_Recurrent):
    """Stacked LSTM baseline."""

    cell = nn.LSTM


@register("rnn")
class RNN(_Recurrent):
    """Stacked Elman RNN (tanh) baseline."""

    cell = nn.RNN


def sinusoidal_positions(n: int, dim: int) -> torch.Tensor:
    """``(n, dim)`` fixed sinusoidal position encodings (any length, no learned table)."""
    pos = torch.arange(n, dtype=torch.float32).unsqueeze(1)
    freq = torch.exp(torch.arange(0, dim, 2, dtype=torch.float32) * (-math.log(10000.0) / dim))
    pe = torch.zeros(n, dim)
    pe[:, 0::2] = torch.sin(pos * freq)
    pe[:, 1::2] = torch.cos(pos * freq[: dim // 2])
    return pe


@register("transformer")
class Transformer(nn.Module):
    """Patch embedding (non-overlapping ``patch`` samples), pre-norm Transformer encoder, average pool, head."""

    def __init__(self, width: int = 128, n_classes: int = 3, in_channels: int = 1, layers: int = 3,
                 heads: int = 4, patch: int = 10, dropout: float = 0.1):
        super().__init__()
        if width % heads:
            raise ValueError(f"transformer width {width} must be divisible by heads {heads}")
        self.embed = nn.Conv1d(in_channels, width, patch, stride=patch)
        layer = nn.TransformerEncoderLayer(width, heads, dim_feedforward=2 * width, dropout=dropout,
                                           batch_first=True, norm_first=True)
        self.encoder = nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)
        self.norm = nn.LayerNorm(width)
        self.head = Head(width, n_classes)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        tokens = self.embed(_channels_last(x).transpose(1, 2)).transpose(1, 2)
        tokens = tokens + sinusoidal_positions(tokens.shape[1], tokens.shape[2]).to(tokens)
        return self.head(self.norm(self.encoder(tokens)).mean(dim=1))
