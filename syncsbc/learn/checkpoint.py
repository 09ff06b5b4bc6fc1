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
import math
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from torch import nn

from ..core.classes import CLASSES
from ..errors import UserError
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


#: Limits on what a checkpoint may ask for, checked before any model is built.
MAX_CHECKPOINT_BYTES = 1 << 30  #: largest checkpoint file
MAX_HEADER_CHARS = 1 << 20  #: longest header JSON
MAX_HEADER_DEPTH = 16  #: deepest nesting of the header JSON
MAX_PARAMETERS = 50_000_000  #: most model parameters (the bundled TCN has about 0.3 million)
MAX_CONFIG_INT = 65_536  #: largest integer in the model config (width, kernel, layers, ...)
MAX_WINDOW = 100_000  #: longest window or stride, samples


def _json_depth(text: str) -> int:
    """Deepest bracket nesting of a JSON text (strings skipped), without parsing it."""
    depth = deepest = 0
    in_string = escaped = False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    return deepest


def _check_fields(header: dict[str, Any], src: str) -> None:
    """Types and ranges of the header's sizes, one line naming the field."""

    def bad(field: str, why: str) -> UserError:
        return UserError(why, source=src, field=f"header.{field}")

    for key in ("window", "stride"):
        v = header[key]
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= MAX_WINDOW:
            raise bad(key, f"must be an integer from 1 to {MAX_WINDOW} samples, got {v!r:.40}")
    rate = header["sample_rate_hz"]
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not 0 < rate <= 1000 or not math.isfinite(rate):
        raise bad("sample_rate_hz", f"must be a rate in (0, 1000] Hz, got {rate!r:.40}")
    norm = header["normalisation"]
    if not isinstance(norm, dict):
        raise bad("normalisation", "must be a mapping with mean_m and std_m")
    for key in ("mean_m", "std_m"):
        v = norm.get(key)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or (key == "std_m" and v <= 0):
            raise bad(f"normalisation.{key}", f"must be a finite number{' above 0' if key == 'std_m' else ''}, got {v!r:.40}")
    for key, v in header["model"].items():
        if isinstance(v, bool) or v is None or isinstance(v, str):
            continue
        if not isinstance(v, (int, float)) or not math.isfinite(v) or not 0 <= v <= MAX_CONFIG_INT:
            raise bad(f"model.{key}", f"must be a number from 0 to {MAX_CONFIG_INT}, got {v!r:.40}")


def _check_shapes(header: dict[str, Any], state: dict[str, torch.Tensor], src: str) -> None:
    """Build the model on the meta device (no memory) and compare its tensors with the file's."""
    try:
        with torch.device("meta"):
            meta = build_model(**header["model"])
    except (TypeError, ValueError, KeyError, RuntimeError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UserError(f"checkpoint model config cannot be built ({first})", source=src, field="header.model") from None
    expected = {k: tuple(v.shape) for k, v in meta.state_dict().items()}
    total = sum(math.prod(shape) for shape in expected.values())
    if total > MAX_PARAMETERS:
        raise UserError(f"the model config asks for {total} parameters (at most {MAX_PARAMETERS})", source=src, field="header.model")
    for name in sorted(set(expected) | set(state)):
        if name not in state:
            raise UserError(f"weights do not match the model config: tensor {name!r} is missing", source=src, field="state")
        if name not in expected:
            raise UserError(f"weights do not match the model config: tensor {name!r} is not part of it", source=src, field="state")
        if tuple(state[name].shape) != expected[name]:
            raise UserError(f"weights do not match the model config: tensor {name!r} has shape {tuple(state[name].shape)}, "
                            f"the config needs {expected[name]}",
                            source=src, field="state")
        if not state[name].dtype.is_floating_point and state[name].dtype != torch.int64:
            raise UserError(f"tensor {name!r} has dtype {state[name].dtype}", source=src, field="state")


def load_checkpoint(path: str | Path) -> Checkpoint:
    """Load and validate a checkpoint; the model comes back in eval mode on the CPU.

    Sizes and shapes the header asks for are checked against :data:`MAX_PARAMETERS` and the file's
    tensors before the model is built, so an edited header cannot allocate more than the file holds.
    """
    header, state = _load(Path(path))
    src = str(path)
    _check_shapes(header, state, src)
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
    if path.stat().st_size > MAX_CHECKPOINT_BYTES:
        raise UserError(f"checkpoint is larger than {MAX_CHECKPOINT_BYTES >> 20} MiB", source=src)
    with path.open("rb") as fh:
        magic = fh.read(4)
    try:
        text, state = _read_torch(path) if magic == _ZIP_MAGIC else _read_safetensors(path)
    except KeyError:
        raise UserError("not a syncsbc classifier checkpoint (no syncsbc header)", source=src) from None
    except Exception as exc:  # any parse failure of untrusted bytes: truncated, corrupt, not a checkpoint
        raise UserError(f"checkpoint is truncated or corrupt ({type(exc).__name__})", source=src) from None
    if not isinstance(text, str) or len(text) > MAX_HEADER_CHARS:
        raise UserError(f"checkpoint header is not a JSON text of at most {MAX_HEADER_CHARS} characters", source=src)
    if _json_depth(text) > MAX_HEADER_DEPTH:
        raise UserError(f"checkpoint header nests deeper than {MAX_HEADER_DEPTH} levels", source=src)
    try:
        header = json.loads(text)
    except (json.JSONDecodeError, TypeError, RecursionError, ValueError):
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
    if not isinstance(header["classes"], list) or tuple(header["classes"]) != CLASSES:
        raise UserError(f"checkpoint classes {header['classes']} differ from {list(CLASSES)}", source=src)
    if not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise UserError("checkpoint state holds something other than tensors", source=src)
    _check_fields(header, src)
    return header, state
