"""Supervised training of an SBC model with early stopping on the validation split.

Seeded and deterministic on the CPU: weights, dropout and batch order come from ``seed`` (inside a forked
torch RNG, so the caller's global state is untouched) with deterministic algorithms on; the same dataset,
config and seed give the same weights. Loss: class-balanced cross-entropy on softmax logits. Inputs are
normalised by the mean and std of the training samples (metres), which the checkpoint records.
"""

from __future__ import annotations

import copy
import hashlib
import json
import time
from dataclasses import asdict, dataclass, field
from typing import Any, Iterable, Protocol

import numpy as np
import torch
from torch import nn

from ..core.classes import CLASSES
from ..errors import UserError
from .checkpoint import make_header
from .dataset import Dataset
from .evaluate import score
from .models import build_model, parameter_count
from .provenance import code_version


@dataclass
class TrainConfig:
    """Training settings. ``window`` and ``stride`` are samples; ``lr`` is Adam's learning rate.

    ``stride`` is recorded in the checkpoint as the inference stride and cuts the validation windows;
    ``train_stride`` (default: ``stride``) cuts the training windows, so long datasets can be subsampled.
    """

    arch: str = "tcn"
    width: int = 128
    window: int = 600
    stride: int = 30
    epochs: int = 30
    batch_size: int = 64
    lr: float = 1e-3
    weight_decay: float = 0.0
    patience: int = 5
    seed: int = 0
    train_stride: int | None = None
    model_options: dict[str, Any] = field(default_factory=dict)


class TrainCallbacks(Protocol):
    """Progress hooks; every method is optional to call (all take plain numbers)."""

    def epoch_start(self, epoch: int, epochs: int, batches: int) -> None: ...

    def batch_end(self, epoch: int, batch: int, loss: float) -> None: ...

    def epoch_end(self, epoch: int, stats: dict[str, float]) -> None: ...


@dataclass
class TrainResult:
    """The best model (eval mode), its checkpoint header, per-epoch history and throughput."""

    model: nn.Module
    header: dict[str, Any]
    history: list[dict[str, float]]
    best_epoch: int
    train_windows_per_s: float


def _windows(ds: Dataset, split: str, cfg: TrainConfig, streams: Iterable[int] | None) -> tuple[np.ndarray, np.ndarray]:
    stride = (cfg.train_stride or cfg.stride) if split == "train" else cfg.stride
    x, y = ds.windows(split, cfg.window, stride, streams)
    if len(x) == 0:
        raise UserError(
            f"the {split} split has no windows of {cfg.window} samples (stride {stride}); use a shorter "
            "window or longer episodes (datagen --duration)",
            source="dataset",
        )
    return x, y


def _proba(model: nn.Module, x: torch.Tensor, batch: int) -> np.ndarray:
    model.eval()
    with torch.inference_mode():
        return torch.cat([torch.softmax(model(x[a:a + batch]), 1) for a in range(0, len(x), batch)]).numpy()


def _conditions(ds: Dataset, keep: list[int] | None) -> dict[str, Any]:
    """``{"conditions": ...}`` the training streams cover, or {} for a dataset that records none."""
    from .card import dataset_conditions

    cond = dataset_conditions(ds.manifest, keep)
    return {} if cond is None else {"conditions": cond}


def dataset_digest(ds: Dataset) -> str:
    """16 hex digits naming a dataset by its manifest (what a checkpoint records as its training data)."""
    return hashlib.sha256(json.dumps(ds.manifest, sort_keys=True).encode()).hexdigest()[:16]


def train(
    ds: Dataset,
    cfg: TrainConfig,
    *,
    streams: Iterable[int] | None = None,
    callbacks: TrainCallbacks | None = None,
) -> TrainResult:
    """Train ``cfg.arch`` on ``ds``'s train split, early-stopping on validation loss.

    ``streams`` restricts training and validation to those stream ids (e.g. some controllers only).
    """
    keep = None if streams is None else list(streams)
    xtr, ytr = _windows(ds, "train", cfg, keep)
    xva, yva = _windows(ds, "val", cfg, keep)
    train_samples = np.concatenate([s.samples for s in ds.split("train") if keep is None or s.stream in keep])
    mean_m = float(train_samples.mean())
    std_m = float(train_samples.std()) or 1.0
    counts = np.bincount(ytr, minlength=len(CLASSES)).astype(np.float64)
    weights = np.where(counts > 0, len(ytr) / (len(CLASSES) * np.maximum(counts, 1)), 0.0)

    was_deterministic = torch.are_deterministic_algorithms_enabled()
    torch.use_deterministic_algorithms(True)
    try:
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(cfg.seed)
            try:
                model = build_model(cfg.arch, width=cfg.width, n_classes=len(CLASSES), **cfg.model_options)
            except (KeyError, TypeError, ValueError) as exc:
                raise UserError(f"cannot build {cfg.arch!r} at width {cfg.width}: {exc}", source="model") from None
            if getattr(model, "pool", "all") == "valid" and cfg.window < model.receptive_field:
                raise UserError(f"valid pooling needs windows of at least the receptive field, "
                                f"{model.receptive_field} samples (--window {cfg.window})", source="--pool")
            result = _fit(model, cfg, (xtr, ytr), (xva, yva), mean_m, std_m, weights, callbacks)
    finally:
        torch.use_deterministic_algorithms(was_deterministic)
    best_state, history, best_epoch, rate = result
    model.load_state_dict(best_state)
    model.eval()
    best = history[best_epoch - 1]
    training = {
        "config": asdict(cfg),
        "epochs_run": len(history),
        "best_epoch": best_epoch,
        "val_loss": best["val_loss"],
        "val_accuracy": best["val_accuracy"],
        "history": history,
        "parameters": parameter_count(model),
        "class_weights": weights.tolist(),
        "windows": {"train": int(len(xtr)), "val": int(len(xva))},
        "streams": keep,
        "dataset_sha256_16": dataset_digest(ds),
        "dataset_info": {**{k: ds.manifest.get(k) for k in ("name", "seeds", "robots", "controllers")},
                         **_conditions(ds, keep)},
        "code_version": code_version(),
        "torch_version": torch.__version__,
    }
    header = make_header(model, window=cfg.window, stride=cfg.stride, sample_rate_hz=ds.sample_rate_hz,
                         mean_m=mean_m, std_m=std_m, training=training)
    return TrainResult(model, header, history, best_epoch, rate)


def _fit(model, cfg, train_xy, val_xy, mean_m, std_m, weights, cb):
    xtr = (torch.from_numpy(train_xy[0]) - mean_m) / std_m
    ytr = torch.from_numpy(train_xy[1])
    xva = (torch.from_numpy(val_xy[0]) - mean_m) / std_m
    yva = val_xy[1]
    loss_fn = nn.CrossEntropyLoss(weight=torch.tensor(weights, dtype=torch.float32))
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    gen = torch.Generator().manual_seed(cfg.seed)
    n_batches = (len(xtr) + cfg.batch_size - 1) // cfg.batch_size
    history: list[dict[str, float]] = []
    best_loss, best_epoch, best_state, stale = float("inf"), 0, None, 0
    seen, busy_s = 0, 0.0
    for epoch in range(1, cfg.epochs + 1):
        if cb:
            cb.epoch_start(epoch, cfg.epochs, n_batches)
        model.train()
        order = torch.randperm(len(xtr), generator=gen)
        total = 0.0
        t0 = time.perf_counter()
        for b in range(n_batches):
            idx = order[b * cfg.batch_size:(b + 1) * cfg.batch_size]
            opt.zero_grad()
            loss = loss_fn(model(xtr[idx]), ytr[idx])
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
            if cb:
                cb.batch_end(epoch, b + 1, total / ((b * cfg.batch_size) + len(idx)))
        busy_s += time.perf_counter() - t0
        seen += len(xtr)
        probs = _proba(model, xva, 4 * cfg.batch_size)
        p = np.clip(probs[np.arange(len(yva)), yva], 1e-12, 1.0)
        val_w = weights[yva]
        stats = {
            "epoch": epoch,
            "train_loss": total / len(xtr),
            "val_loss": float(np.sum(-np.log(p) * val_w) / max(val_w.sum(), 1e-12)),
            "val_accuracy": score(yva, probs).accuracy,
        }
        history.append(stats)
        if cb:
            cb.epoch_end(epoch, stats)
        if stats["val_loss"] < best_loss - 1e-6:
            best_loss, best_epoch, stale = stats["val_loss"], epoch, 0
            best_state = copy.deepcopy(model.state_dict())
        else:
            stale += 1
            if stale >= cfg.patience:
                break
    return best_state, history, best_epoch, seen / max(busy_s, 1e-9)
