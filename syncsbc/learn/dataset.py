"""Labelled ToF datasets: streams split 70/15/15 before windowing, stored as ``.npz`` + JSON manifest.

A dataset is a directory holding ``streams.npz`` (every split segment's samples, concatenated) and
``manifest.json`` (format version, classes, sample rate, one record per stream, split sizes, and whatever
produced the data: scenario, seeds, code version). Each stream is one robot's stabilized ToF readings in
metres from one episode; it is cut into three contiguous segments (train, validation, test) *before*
windows are extracted, so no sample is shared between splits.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from ..core.classes import CLASSES
from ..errors import UserError

SPLITS: tuple[str, ...] = ("train", "val", "test")
SPLIT_FRACTIONS: tuple[float, float, float] = (0.70, 0.15, 0.15)
FORMAT = "syncsbc-dataset"
FORMAT_VERSION = 1
MANIFEST = "manifest.json"
ARRAYS = "streams.npz"


def split_bounds(n: int, fractions: Sequence[float] = SPLIT_FRACTIONS) -> list[tuple[int, int]]:
    """Contiguous ``[start, end)`` sample ranges of each split for a stream of ``n`` samples."""
    if len(fractions) != len(SPLITS) or any(f < 0 for f in fractions) or abs(sum(fractions) - 1) > 1e-9:
        raise ValueError(f"split fractions must be {len(SPLITS)} non-negative numbers summing to 1")
    cuts = [0]
    acc = 0.0
    for f in fractions[:-1]:
        acc += f
        cuts.append(int(round(acc * n)))
    cuts.append(n)
    return [(cuts[i], cuts[i + 1]) for i in range(len(SPLITS))]


def window_starts(n: int, window: int, stride: int) -> np.ndarray:
    """Start indices of every full window of ``window`` samples in ``n`` samples, ``stride`` apart."""
    if window < 1 or stride < 1:
        raise ValueError("window and stride must be at least 1 sample")
    if n < window:
        return np.zeros(0, dtype=np.int64)
    return np.arange(0, n - window + 1, stride, dtype=np.int64)


def make_windows(samples: np.ndarray, window: int, stride: int) -> np.ndarray:
    """Windows of one segment as a ``(k, window)`` float32 array (a copy, contiguous)."""
    x = np.asarray(samples, dtype=np.float32)
    starts = window_starts(len(x), window, stride)
    if len(starts) == 0:
        return np.zeros((0, window), dtype=np.float32)
    view = np.lib.stride_tricks.sliding_window_view(x, window)
    return np.ascontiguousarray(view[starts])


@dataclass
class Segment:
    """One split's contiguous part of one stream: ToF samples in metres, a class index, its origin."""

    samples: np.ndarray
    label: int
    split: str
    stream: int


@dataclass
class Dataset:
    """Split segments plus the manifest describing them. Build with :func:`from_streams`."""

    segments: list[Segment]
    manifest: dict[str, Any] = field(default_factory=dict)

    @property
    def classes(self) -> tuple[str, ...]:
        return tuple(self.manifest.get("classes", CLASSES))

    @property
    def sample_rate_hz(self) -> float:
        return float(self.manifest["sample_rate_hz"])

    def split(self, name: str) -> list[Segment]:
        """Segments of one split (``train``, ``val`` or ``test``), or of every split for ``all``."""
        if name == "all":
            return list(self.segments)
        if name not in SPLITS:
            raise ValueError(f"unknown split {name!r}; expected one of {', '.join(SPLITS)} or all")
        return [s for s in self.segments if s.split == name]

    def windows(
        self, name: str, window: int, stride: int, streams: Iterable[int] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(X (k, window) float32 metres, y (k,) int64)`` of one split; ``streams`` keeps only those ids.

        Windows never cross a segment boundary, also for ``all`` (a fresh dataset scored as a whole).
        """
        keep = None if streams is None else set(streams)
        xs, ys = [], []
        for seg in self.split(name):
            if keep is not None and seg.stream not in keep:
                continue
            w = make_windows(seg.samples, window, stride)
            xs.append(w)
            ys.append(np.full(len(w), seg.label, dtype=np.int64))
        if not xs:
            return np.zeros((0, window), dtype=np.float32), np.zeros(0, dtype=np.int64)
        return np.concatenate(xs), np.concatenate(ys)

    def streams_where(self, **match: Any) -> list[int]:
        """Ids of streams whose manifest record has every given key equal to the given value."""
        return [
            i for i, rec in enumerate(self.manifest.get("streams", []))
            if all(rec.get(k) == v for k, v in match.items())
        ]

    def split_sizes(self, window: int | None = None, stride: int | None = None) -> dict[str, dict[str, int]]:
        """Samples (and windows, when ``window`` and ``stride`` are given) per split."""
        out: dict[str, dict[str, int]] = {}
        for name in SPLITS:
            segs = self.split(name)
            row = {"samples": int(sum(len(s.samples) for s in segs))}
            if window is not None and stride is not None:
                row["windows"] = int(sum(len(window_starts(len(s.samples), window, stride)) for s in segs))
            out[name] = row
        return out


def from_streams(
    streams: Sequence[np.ndarray],
    labels: Sequence[str | int],
    *,
    sample_rate_hz: float,
    records: Sequence[dict[str, Any]] | None = None,
    info: dict[str, Any] | None = None,
    fractions: Sequence[float] = SPLIT_FRACTIONS,
) -> Dataset:
    """Split each whole stream (ToF metres) 70/15/15 and build a :class:`Dataset`.

    ``labels`` are class names or indices into :data:`CLASSES`; ``records`` carry per-stream metadata
    (episode, controller, robot, seed, ...); ``info`` is merged into the manifest (scenario, seeds, ...).
    """
    if len(streams) != len(labels):
        raise ValueError("one label per stream")
    recs = [dict(r) for r in records] if records is not None else [{} for _ in streams]
    if len(recs) != len(streams):
        raise ValueError("one record per stream")
    segments: list[Segment] = []
    for i, (x, lab) in enumerate(zip(streams, labels)):
        k = CLASSES.index(lab) if isinstance(lab, str) else int(lab)
        if not 0 <= k < len(CLASSES):
            raise ValueError(f"label {lab!r} is not a class index")
        x = np.asarray(x, dtype=np.float32)
        recs[i].update(behavior=CLASSES[k], samples=int(len(x)))
        for name, (a, b) in zip(SPLITS, split_bounds(len(x), fractions)):
            segments.append(Segment(x[a:b].copy(), k, name, i))
    manifest = dict(info or {})
    manifest.update(
        format=FORMAT,
        format_version=FORMAT_VERSION,
        classes=list(CLASSES),
        sample_rate_hz=float(sample_rate_hz),
        split_fractions=list(fractions),
        streams=recs,
    )
    ds = Dataset(segments, manifest)
    ds.manifest["split_sizes"] = ds.split_sizes(manifest.get("window"), manifest.get("stride"))
    return ds


def save_dataset(ds: Dataset, path: str | Path) -> Path:
    """Write ``path/streams.npz`` (compressed) and ``path/manifest.json``; return the directory."""
    root = Path(path)
    root.mkdir(parents=True, exist_ok=True)
    segs = ds.segments
    lengths = np.array([len(s.samples) for s in segs], dtype=np.int64)
    arrays = {
        "samples_m": np.concatenate([s.samples for s in segs]).astype(np.float32) if segs
        else np.zeros(0, np.float32),
        "lengths": lengths,
        "labels": np.array([s.label for s in segs], dtype=np.int64),
        "splits": np.array([SPLITS.index(s.split) for s in segs], dtype=np.int64),
        "streams": np.array([s.stream for s in segs], dtype=np.int64),
    }
    np.savez_compressed(root / ARRAYS, **arrays)
    (root / MANIFEST).write_text(json.dumps(ds.manifest, indent=2, sort_keys=True) + "\n")
    return root


def load_dataset(path: str | Path) -> Dataset:
    """Read a dataset directory (or its ``manifest.json``); any defect is a one-line :class:`UserError`."""
    root = Path(path)
    if root.name == MANIFEST:
        root = root.parent
    src = str(root)
    if not root.is_dir():
        raise UserError("dataset directory not found", source=src)
    mpath, apath = root / MANIFEST, root / ARRAYS
    for p in (mpath, apath):
        if not p.is_file():
            raise UserError(f"dataset is missing {p.name}", source=src)
    try:
        manifest = json.loads(mpath.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise UserError(f"manifest is not valid JSON ({exc})", source=str(mpath)) from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise UserError("not a syncsbc dataset manifest", source=str(mpath))
    if manifest.get("format_version") != FORMAT_VERSION:
        raise UserError(
            f"dataset format version {manifest.get('format_version')!r} is not supported "
            f"(this syncsbc reads version {FORMAT_VERSION}); regenerate it with 'syncsbc datagen'",
            source=str(mpath),
        )
    if tuple(manifest.get("classes", ())) != CLASSES:
        raise UserError(f"dataset classes {manifest.get('classes')} differ from {list(CLASSES)}", source=str(mpath))
    try:
        with np.load(apath, allow_pickle=False) as z:
            arrays = {k: z[k] for k in ("samples_m", "lengths", "labels", "splits", "streams")}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise UserError(f"{ARRAYS} is truncated or corrupt ({type(exc).__name__})", source=src) from None
    lengths = arrays["lengths"]
    n_seg = len(lengths)
    if (
        any(len(arrays[k]) != n_seg for k in ("labels", "splits", "streams"))
        or int(lengths.sum()) != len(arrays["samples_m"])
        or (n_seg and (lengths.min() < 0 or arrays["splits"].min() < 0 or arrays["splits"].max() >= len(SPLITS)))
        or (n_seg and (arrays["labels"].min() < 0 or arrays["labels"].max() >= len(CLASSES)))
    ):
        raise UserError(f"{ARRAYS} does not match its manifest (inconsistent lengths or labels)", source=src)
    offsets = np.concatenate([[0], np.cumsum(lengths)])
    x = arrays["samples_m"].astype(np.float32, copy=False)
    segments = [
        Segment(x[offsets[i]:offsets[i + 1]], int(arrays["labels"][i]), SPLITS[int(arrays["splits"][i])],
                int(arrays["streams"][i]))
        for i in range(n_seg)
    ]
    return Dataset(segments, manifest)
