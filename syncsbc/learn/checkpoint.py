"""Classifier checkpoints: weights plus a JSON header, never pickled objects.

The header holds the format version, the model config (``build_model(**config)``), class names, input
normalisation (mean and std of the training ToF samples, metres), window and stride (samples), the sample
rate the model was trained at (Hz) and training metadata. Two containers, chosen by file suffix:

- ``.safetensors``: a safetensors file whose metadata entry ``syncsbc`` is the header JSON;
- anything else (``.pt``): ``torch.save`` of ``{"syncsbc_header": <JSON str>, "state_dict": {...}}``, which
  ``torch.load(path, weights_only=True)`` reads.

Loading detects the container from the file's first bytes. A missing, truncated, corrupt, other-format
or other-version file is a one-line :class:`~syncsbc.errors.UserError`; nothing in it is executed.
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from torch import nn

from ..errors import UserError
from .dataset import CLASSES
from .models import ARCHITECTURES, build_model

FORMAT = "syncsbc-classifier"
FORMAT_VERSION = 1
_META_KEY = "syncsbc"
_REQUIRED = ("model", "classes", "normalisation", "window", "stride", "sample_rate_hz", "training")
_ZIP_MAGIC = b"PK\x03\x04"


@dataclass
class Checkpoint:
    """A loaded classifier: the model in eval mode and its header."""

    model: nn.Module
    header: dict[str, Any]

    @property
    def classes(self) -> tuple[str, ...]:
        return tuple(self.header["classes"])

    @property
    def window(self) -> int:
        """Window length T, samples."""
        return int(self.header["window"])

    @property
    def stride(self) -> int:
        """Stride between windows the model was trained with, samples."""
        return int(self.header["stride"])

    @property
    def sample_rate_hz(self) -> float:
        return float(self.header["sample_rate_hz"])

    @property
    def mean_m(self) -> float:
        return float(self.header["normalisation"]["mean_m"])

    @property
    def std_m(self) -> float:
        return float(self.header["normalisation"]["std_m"])


def make_header(
    model: nn.Module,
    *,
    window: int,
    stride: int,
    sample_rate_hz: float,
    mean_m: float,
    std_m: float,
    training: dict[str, Any],
    classes: tuple[str, ...] = CLASSES,
) -> dict[str, Any]:
    """The header for ``model`` (built by :func:`~syncsbc.learn.models.build_model`)."""
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "model": dict(model.config),
        "classes": list(classes),
        "normalisation": {"mean_m": float(mean_m), "std_m": float(std_m)},
        "window": int(window),
        "stride": int(stride),
        "sample_rate_hz": float(sample_rate_hz),
        "training": training,
    }


def save_checkpoint(path: str | Path, model: nn.Module, header: dict[str, Any]) -> Path:
    """Write ``model``'s weights and ``header``; the container follows the suffix (see module doc)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().cpu().contiguous() for k, v in model.state_dict().items()}
    text = json.dumps(header, sort_keys=True)
    if path.suffix == ".safetensors":
        from safetensors.torch import save_file

        save_file(state, str(path), metadata={_META_KEY: text})
    else:
        torch.save({"syncsbc_header": text, "state_dict": state}, path)
    return path


def _read_safetensors(path: Path) -> tuple[str, dict[str, torch.Tensor]]:
    from safetensors import safe_open

    raw = path.read_bytes()
    if len(raw) < 8:
        raise ValueError("file is shorter than a safetensors header")
    (n,) = struct.unpack("<Q", raw[:8])
    if n > len(raw) - 8:
        raise ValueError("header runs past the end of the file")
    with safe_open(str(path), framework="pt") as f:
        meta = f.metadata() or {}
        tensors = {k: f.get_tensor(k) for k in f.keys()}
    if _META_KEY not in meta:
        raise KeyError("no syncsbc header")
    return meta[_META_KEY], tensors


def _read_torch(path: Path) -> tuple[str, dict[str, torch.Tensor]]:
    obj = torch.load(path, map_location="cpu", weights_only=True)
    if not isinstance(obj, dict) or "syncsbc_header" not in obj or not isinstance(obj.get("state_dict"), dict):
        raise KeyError("no syncsbc header")
    return obj["syncsbc_header"], obj["state_dict"]


def read_header(path: str | Path) -> dict[str, Any]:
    """Only the validated header of a checkpoint (weights are read but no model is built)."""
    return _load(Path(path))[0]


def load_checkpoint(path: str | Path) -> Checkpoint:
    """Load and validate a checkpoint; the model comes back in eval mode on the CPU."""
    header, state = _load(Path(path))
    src = str(path)
    try:
        model = build_model(**header["model"])
    except (TypeError, ValueError, KeyError) as exc:
        raise UserError(f"checkpoint model config cannot be built ({exc})", source=src) from None
    try:
        model.load_state_dict(state, strict=True)
    except RuntimeError:
        raise UserError("checkpoint weights do not match its model config (corrupt or edited)", source=src) from None
    model.eval()
    return Checkpoint(model, header)


def _load(path: Path) -> tuple[dict[str, Any], dict[str, torch.Tensor]]:
    src = str(path)
    if not path.is_file():
        raise UserError("checkpoint file not found", source=src)
    with path.open("rb") as fh:
        magic = fh.read(4)
    try:
        text, state = _read_torch(path) if magic == _ZIP_MAGIC else _read_safetensors(path)
    except KeyError:
        raise UserError("not a syncsbc classifier checkpoint (no syncsbc header)", source=src) from None
    except Exception as exc:  # any parse failure of untrusted bytes: truncated, corrupt, not a checkpoint
        raise UserError(f"checkpoint is truncated or corrupt ({type(exc).__name__})", source=src) from None
    try:
        header = json.loads(text)
    except (json.JSONDecodeError, TypeError):
        raise UserError("checkpoint header is not valid JSON", source=src) from None
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise UserError("not a syncsbc classifier checkpoint", source=src)
    if header.get("format_version") != FORMAT_VERSION:
        raise UserError(
            f"checkpoint format version {header.get('format_version')!r} is not supported "
            f"(this syncsbc reads version {FORMAT_VERSION}); retrain it with 'syncsbc train'",
            source=src,
        )
    missing = [k for k in _REQUIRED if k not in header]
    if missing:
        raise UserError(f"checkpoint header lacks {', '.join(missing)}", source=src)
    if not isinstance(header["model"], dict) or header["model"].get("arch") not in ARCHITECTURES:
        raise UserError(f"checkpoint names an unknown architecture {header['model']!r}", source=src)
    if tuple(header["classes"]) != CLASSES:
        raise UserError(f"checkpoint classes {header['classes']} differ from {list(CLASSES)}", source=src)
    if not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise UserError("checkpoint state holds something other than tensors", source=src)
    return header, state
