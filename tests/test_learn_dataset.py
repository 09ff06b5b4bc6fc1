"""Dataset format: contiguous 70/15/15 split before windowing, windowing, npz + manifest round trip, bad input."""

import json
import zipfile

import numpy as np
import pytest

from syncsbc.core.classes import CLASSES
from syncsbc.errors import UserError
from syncsbc.learn.dataset import (
    SPLITS, from_streams, load_dataset, make_windows, save_dataset, split_bounds, window_starts,
)


def _ds(lengths=(500, 333, 101)):
    # Every sample value is unique (stream id * 1e4 + index), so shared samples would be visible.
    streams = [np.arange(n, dtype=np.float32) + 1e4 * i for i, n in enumerate(lengths)]
    return from_streams(streams, [i % 3 for i in range(len(lengths))], sample_rate_hz=22.0,
                        records=[{"robot": i} for i in range(len(lengths))], info={"name": "t"})


def test_class_order():
    assert CLASSES == ("aggregation", "cyclic_pursuit", "dispersal")


@pytest.mark.parametrize("n", [0, 1, 7, 100, 1001])
def test_split_bounds_contiguous_and_proportional(n):
    b = split_bounds(n)
    assert b[0][0] == 0 and b[-1][1] == n
    assert all(b[i][1] == b[i + 1][0] for i in range(2))
    if n >= 100:
        assert abs((b[0][1] - b[0][0]) / n - 0.70) < 0.01
        assert abs((b[1][1] - b[1][0]) / n - 0.15) < 0.01


def test_split_before_windowing_shares_no_sample():
    ds = _ds()
    seen = {}
    for name in SPLITS:
        x, _ = ds.windows(name, window=16, stride=3)
        seen[name] = set(np.unique(x).tolist())
    assert not seen["train"] & seen["val"] and not seen["train"] & seen["test"] and not seen["val"] & seen["test"]
    # each split segment is one contiguous run of its stream
    for seg in ds.segments:
        assert np.all(np.diff(seg.samples) == 1)


def test_windows_match_a_plain_loop():
    x = np.arange(50, dtype=np.float32)
    w = make_windows(x, 8, 5)
    ref = [x[s:s + 8] for s in range(0, 50 - 8 + 1, 5)]
    assert np.array_equal(w, np.stack(ref))
    assert list(window_starts(7, 8, 1)) == []
    with pytest.raises(ValueError):
        window_starts(10, 0, 1)


def test_round_trip(tmp_path):
    ds = _ds()
    save_dataset(ds, tmp_path / "d")
    back = load_dataset(tmp_path / "d" / "manifest.json")
    assert back.manifest == json.loads(json.dumps(ds.manifest))
    for a, b in zip(ds.segments, back.segments):
        assert (a.label, a.split, a.stream) == (b.label, b.split, b.stream)
        assert np.array_equal(a.samples, b.samples)
    xa, _ = ds.windows("all", 10, 2)
    assert len(xa) == sum(len(ds.windows(n, 10, 2)[0]) for n in SPLITS)
    x1, y1 = ds.windows("test", 10, 2)
    x2, y2 = back.windows("test", 10, 2)
    assert np.array_equal(x1, x2) and np.array_equal(y1, y2)
    assert ds.split_sizes(10, 2)["train"]["samples"] == sum(split_bounds(n)[0][1] for n in (500, 333, 101))


def test_missing_truncated_and_other_version(tmp_path):
    with pytest.raises(UserError, match="not found"):
        load_dataset(tmp_path / "nope")
    d = save_dataset(_ds(), tmp_path / "d")
    raw = (d / "streams.npz").read_bytes()
    (d / "streams.npz").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(UserError, match="truncated or corrupt"):
        load_dataset(d)
    d = save_dataset(_ds(), tmp_path / "e")
    m = json.loads((d / "manifest.json").read_text())
    m["format_version"] = 99
    (d / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(UserError, match="version 99"):
        load_dataset(d)
    (d / "manifest.json").write_text("{not json")
    with pytest.raises(UserError, match="not valid JSON"):
        load_dataset(d)
    (d / "manifest.json").unlink()
    with pytest.raises(UserError, match="missing manifest.json"):
        load_dataset(d)


def test_inconsistent_arrays_are_rejected(tmp_path):
    d = save_dataset(_ds(), tmp_path / "d")
    with np.load(d / "streams.npz") as z:
        arrays = {k: z[k] for k in z.files}
    arrays["lengths"] = arrays["lengths"] + 1
    np.savez_compressed(d / "streams.npz", **arrays)
    with pytest.raises(UserError, match="does not match"):
        load_dataset(d)


def test_pickled_arrays_are_refused(tmp_path):
    d = save_dataset(_ds(), tmp_path / "d")
    with np.load(d / "streams.npz") as z:
        arrays = {k: z[k] for k in z.files}
    arrays["samples_m"] = np.array([object()] * len(arrays["samples_m"]), dtype=object)
    with zipfile.ZipFile(d / "streams.npz", "w") as z:  # an object array needs pickle: never loaded
        for k, v in arrays.items():
            with z.open(f"{k}.npy", "w") as fh:
                np.lib.format.write_array(fh, v, allow_pickle=True)
    with pytest.raises(UserError, match="truncated or corrupt"):
        load_dataset(d)
