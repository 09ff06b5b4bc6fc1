"""Streaming TCN inference: each robot's per-layer activations kept over its stream, so a due window costs
the stride's new samples plus the window's padded prefix, not the whole window.

The TCN (:class:`~.models.TCN`) is causal with receptive field ``R`` (125 samples for kernel 3 and
dilations 1..16: ``1 + sum over its convolutions of (kernel - 1) * dilation``), and its head averages the
last block's output over the ``W`` positions of a window, each convolution zero-padded on the left. The
windowed pass's output at window position ``t >= R - 1`` sees only samples inside the window, so it equals
the output at that sample of the same network run over the robot's whole stream; the first ``R - 1``
positions see the padding. So the pooled feature of the window ending at sample ``c`` is, exactly::

    ( sum_{t < R-1} blocks(window[:R-1])[t]            # the padded prefix, recomputed: R-1 samples of work
      + P(c) - P(c - W + R - 1) ) / W                  # P(n): sum of the stream outputs before sample n

Stream outputs are computed as samples fall due (``stride`` new samples per window), each convolution
continuing from the last ``(kernel - 1) * dilation`` inputs it saw (its ring buffer, per robot and layer:
the fast-WaveNet technique). ``P`` is kept per robot in float64, with snapshots at the samples where later
windows' streamed part starts. Predictions equal the windowed pass (:class:`~.windows.WindowClassifier`
on the same model) to float rounding; ``tests/test_learn_streaming.py`` holds them to 1e-5.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from .models import TCN, CausalConv1d, TemporalBlock
from .windows import WindowClassifier, WindowModel


@dataclass(frozen=True)
class _Conv:
    """One causal convolution: ``matrix`` (Cout, k * Cin) with column ``j * Cin + i`` = weight[:, i, j],
    ``bias`` (Cout, 1) or None, kernel ``k``, dilation and left context ``(k - 1) * dilation`` (samples)."""

    matrix: torch.Tensor
    bias: torch.Tensor | None
    kernel: int
    dilation: int
    left: int

    @classmethod
    def of(cls, conv: nn.Conv1d, dilation: int, left: int) -> "_Conv":
        w = conv.weight.detach()
        cout, cin, k = w.shape
        bias = None if conv.bias is None else conv.bias.detach().reshape(cout, 1)
        return cls(w.permute(0, 2, 1).reshape(cout, k * cin).contiguous(), bias, k, dilation, left)

    def __call__(self, a: torch.Tensor) -> torch.Tensor:
        """``a`` (B, Cin, left + n): context then new inputs -> (B, Cout, n), as one matrix product.

        (Faster than ``conv1d`` on the short dilated inputs of a stream, where its dilated path is slow.)"""
        n = a.shape[2] - self.left
        d = self.dilation
        cols = a if self.kernel == 1 else torch.cat([a[:, :, j * d:j * d + n] for j in range(self.kernel)], dim=1)
        out = torch.matmul(self.matrix, cols)
        return out if self.bias is None else out + self.bias


def _tcn_of(model: nn.Module) -> TCN | None:
    m = getattr(model, "model", model)
    return m if isinstance(m, TCN) else None


def streamable(model: WindowModel | nn.Module) -> bool:
    """Whether ``model`` (a Classifier or a network) is a TCN whose blocks this module can stream, over
    windows (``model.window``, when it has one) at least its receptive field long."""
    tcn = _tcn_of(model)
    if tcn is None:
        return False
    if tcn.blocks[0].body[0].in_channels != 1:
        return False  # the windows hold one ToF channel
    for block in tcn.blocks:
        if not isinstance(block, TemporalBlock) or len(block.body) != 6:
            return False
        kinds = [type(m) for m in block.body]
        if kinds != [CausalConv1d, nn.ReLU, nn.Dropout, CausalConv1d, nn.ReLU, nn.Dropout]:
            return False
        if not isinstance(block.skip, (nn.Conv1d, nn.Identity)):
            return False
    rf = 1 + sum(block.body[i].left for block in tcn.blocks for i in (0, 3))
    return int(getattr(model, "window", rf)) >= rf


class TCNStream:
    """A TCN's blocks as causal convolutions that continue a stream: :meth:`run` takes new samples and each
    layer's left context, returns the last block's outputs and the contexts to continue from."""

    def __init__(self, tcn: TCN):
        self.blocks: list[tuple[_Conv, _Conv, _Conv | None]] = []
        self.contexts: list[tuple[int, int]] = []  #: input channels and left context (samples) per convolution
        for block in tcn.blocks:
            c1, c2 = block.body[0], block.body[3]
            skip = _Conv.of(block.skip, 1, 0) if isinstance(block.skip, nn.Conv1d) else None
            self.blocks.append((_Conv.of(c1, c1.dilation[0], c1.left), _Conv.of(c2, c2.dilation[0], c2.left), skip))
            self.contexts += [(c1.in_channels, c1.left), (c2.in_channels, c2.left)]
        self.width = int(tcn.blocks[-1].body[3].out_channels)
        self.receptive_field = 1 + sum(left for _, left in self.contexts)

    def run(self, x: torch.Tensor, ctx: list[torch.Tensor]) -> tuple[torch.Tensor, list[torch.Tensor]]:
        """``x`` (B, Cin, n) new normalised samples; ``ctx[i]`` (B, C_i, left_i) the last inputs convolution
        i saw. Returns the last block's outputs (B, width, n) and the updated contexts."""
        new_ctx: list[torch.Tensor] = []
        i = 0
        for c1, c2, skip in self.blocks:
            a = torch.cat((ctx[i], x), dim=2)
            h = torch.relu(c1(a))
            b = torch.cat((ctx[i + 1], h), dim=2)
            h = torch.relu(c2(b))
            new_ctx += [a[:, :, a.shape[2] - c1.left:], b[:, :, b.shape[2] - c2.left:]]
            x = torch.relu(h + (x if skip is None else skip(x)))
            i += 2
        return x, new_ctx


class StreamingClassifier(WindowClassifier):
    """:class:`~.windows.WindowClassifier` for a TCN :class:`~.inference.Classifier`, streaming (module doc).

    Needs ``window >= receptive field``; ``stride`` is free. A robot that pushes more than ``window``
    samples between two due windows (a stride longer than the window) restarts its stream at the window's
    first sample, which is still exact.
    """

    inference = "streaming"

    def __init__(self, classifier, n_robots: int, *, stride: int | None = None):
        if not streamable(classifier):
            raise ValueError("streaming inference needs a TCN classifier whose window covers its receptive field")
        super().__init__(classifier, n_robots, stride=stride)
        self.clf = classifier
        self.net = TCNStream(_tcn_of(classifier))
        self.rf = self.net.receptive_field
        #: pool="valid": the pooled feature is the streamed part alone (no padded prefix to recompute)
        self.valid = getattr(_tcn_of(classifier), "pool", "all") == "valid"
        #: samples of a window whose output is streamed: positions rf-1 .. window-1
        self.streamed = self.window - self.rf + 1
        self._slots = self.streamed // self.stride + 1
        n, c = self.n_robots, self.net.width
        self._ctx = [torch.zeros(n, ch, left) for ch, left in self.net.contexts]
        self._done = np.zeros(n, dtype=np.int64)  # samples already run through the stream
        self._p = np.zeros((n, c))  # P(done): sum of stream outputs so far, float64
        self._snap = np.zeros((n, self._slots, c))  # P at samples rf-1 + k*stride, slot k % slots
        self._mean = float(classifier._mean)
        self._std = float(classifier._std)
        self.max_batch = int(getattr(classifier, "max_batch", 64))

    def _normalised(self, x: np.ndarray) -> torch.Tensor:
        """``(k, n)`` metres -> ``(k, 1, n)`` float32 as the windowed pass normalises them."""
        return ((torch.from_numpy(np.ascontiguousarray(x, dtype=np.float32)) - self._mean) / self._std).unsqueeze(1)

    def _capture(self, robots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Advance the due robots' streams to now; keep each window's prefix samples and streamed sum."""
        c = self._count[robots]
        gap = c - self._done[robots] > self.window
        if gap.any():
            self._restart(robots[gap], c[gap] - self.window)
        todo = c - self._done[robots]
        with torch.inference_mode():
            for n in np.unique(todo[todo > 0]).tolist():
                group = robots[todo == n]
                for a in range(0, len(group), self.max_batch):
                    self._advance(group[a:a + self.max_batch], n)
        start = c - self.streamed  # = rf - 1 + k * stride
        slot = ((start - (self.rf - 1)) // self.stride) % self._slots
        streamed_sum = self._p[robots] - self._snap[robots, slot]
        prefix_len = 0 if self.valid else self.rf - 1
        return self._window_samples(robots, 0, prefix_len), streamed_sum

    def _restart(self, robots: np.ndarray, at: np.ndarray) -> None:
        """Begin the streams of ``robots`` afresh at sample ``at`` (zero contexts, P(at) = 0)."""
        idx = torch.from_numpy(robots)
        for ctx in self._ctx:
            ctx[idx] = 0.0
        self._done[robots] = at
        self._p[robots] = 0.0

    def _advance(self, robots: np.ndarray, n: int) -> None:
        """Run the last ``n`` samples of each robot through the stream (all of them not yet run)."""
        idx = torch.from_numpy(robots)
        x = self._normalised(self._window_samples(robots, self.window - n, n))
        h, ctx = self.net.run(x, [c.index_select(0, idx) for c in self._ctx])
        for store, new in zip(self._ctx, ctx):
            store[idx] = new
        cs = h.double().cumsum(dim=2).transpose(1, 2).numpy()  # (k, n, C): cs[:, j] = sum of outputs 0..j
        first = self._done[robots]  # the chunk covers samples first .. first + n - 1
        base = self._p[robots]
        # snapshots P(p) for p in (first, first + n] with p = rf - 1 + k * stride
        lo = np.maximum(first + 1, self.rf - 1)
        p = lo + (self.rf - 1 - lo) % self.stride
        rows = np.arange(len(robots))
        while True:
            live = p <= first + n
            if not live.any():
                break
            r = rows[live]
            slot = ((p[live] - (self.rf - 1)) // self.stride) % self._slots
            self._snap[robots[r], slot] = base[r] + cs[r, p[live] - first[r] - 1]
            p = p + self.stride
        self._p[robots] = base + cs[:, -1]
        self._done[robots] = first + n

    def _classify(self, items: list[tuple[np.ndarray, np.ndarray]], truth: np.ndarray) -> np.ndarray:
        prefix = np.concatenate([i[0] for i in items])
        streamed = np.concatenate([i[1] for i in items])
        model = self.clf.model
        out = np.empty((len(prefix), len(self.clf.classes)), dtype=np.float32)
        with torch.inference_mode():
            if self.valid:
                pooled = (torch.from_numpy(streamed) / self.streamed).float()
                out[:] = torch.softmax(model.head(pooled), dim=1).numpy()
                return out
            for a in range(0, len(prefix), self.max_batch):
                x = self._normalised(prefix[a:a + self.max_batch])
                zeros = [torch.zeros(len(x), ch, left) for ch, left in self.net.contexts]
                head = self.net.run(x, zeros)[0].sum(dim=2, dtype=torch.float64)
                pooled = ((head + torch.from_numpy(streamed[a:a + self.max_batch])) / self.window).float()
                out[a:a + len(x)] = torch.softmax(model.head(pooled), dim=1).numpy()
        return out

    def reset(self, robots: np.ndarray | None = None) -> None:
        super().reset(robots)
        sel = np.arange(self.n_robots) if robots is None else np.asarray(robots, dtype=np.int64)
        self._restart(sel, np.zeros(len(sel), dtype=np.int64))
