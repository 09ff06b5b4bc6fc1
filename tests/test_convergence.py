"""Convergence bands (JSON in and out) and the t_GT detector, streaming against offline."""

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from syncsbc.errors import UserError
from syncsbc.measure.bands import Band, Bands, BehaviorBands, load_bands
from syncsbc.measure.convergence import (
    ConvergenceDetector,
    converged_mask,
    detect_convergence,
    first_hold,
    segment_convergence,
    segments_converged_mask,
)
from syncsbc.measure.metrics import METRIC_NAMES

BANDS = Bands(
    behaviors={
        "aggregation": BehaviorBands({"scatter": Band(hi=0.05)}, hold_s=2.0),
        "cyclic_pursuit": BehaviorBands(
            {"scatter": Band(0.05, 0.35), "group_rotation": Band(lo=0.02, abs=True)}, hold_s=1.0
        ),
    }
)


def values(scatter: float, gr: float = 0.0) -> dict[str, float]:
    return {"scatter": scatter, "radial_variance": 0.0, "average_speed": 0.05, "angular_momentum": 0.0, "group_rotation": gr}


def stream(times, scatters, hold_s=None, behavior="aggregation"):
    det = ConvergenceDetector(BANDS, behavior, hold_s=hold_s)
    flags = [det.update(t, values(s)) for t, s in zip(times, scatters)]
    return det, flags


# ---------------------------------------------------------------- bands


def test_band_contains():
    b = Band(0.1, 0.2)
    assert b.contains(0.1) and b.contains(0.2) and not b.contains(0.21)
    assert not b.contains(math.nan)
    assert not Band().contains(math.nan)
    assert Band(lo=0.5, abs=True).contains(-0.6) and not Band(lo=0.5).contains(-0.6)
    np.testing.assert_array_equal(b.contains(np.array([0.0, 0.15, np.nan])), [False, True, False])
    with pytest.raises(ValueError):
        Band(0.3, 0.2)


def test_behavior_bands_validation():
    with pytest.raises(ValueError):
        BehaviorBands({}, hold_s=1)
    with pytest.raises(ValueError):
        BehaviorBands({"speed": Band()}, hold_s=1)
    with pytest.raises(ValueError):
        BehaviorBands({"scatter": Band()}, hold_s=-1)


def test_builtin_bands_cover_the_three_behaviors():
    b = load_bands("builtin")
    assert set(b.behaviors) == {"aggregation", "cyclic_pursuit", "dispersal"}
    for bb in b.behaviors.values():
        assert set(bb.bands) <= set(METRIC_NAMES) and bb.hold_s >= 0
    # Aggregation is compact, dispersal spread out: their scatter bands do not overlap.
    assert b["aggregation"].bands["scatter"].hi < b["dispersal"].bands["scatter"].lo


def test_json_round_trip(tmp_path):
    p = tmp_path / "b.json"
    BANDS.save(p)
    again = load_bands(str(p))
    assert again.to_dict() == BANDS.to_dict()
    raw = json.loads(p.read_text())
    assert raw["behaviors"]["aggregation"]["bands"]["scatter"] == {"lo": None, "hi": 0.05}
    assert raw["behaviors"]["cyclic_pursuit"]["bands"]["group_rotation"]["abs"] is True


@pytest.mark.parametrize(
    "text, needle",
    [
        ("{not json", "invalid JSON"),
        ("[]", "JSON object"),
        ('{"behaviors": {}}', "behaviors"),
        ('{"behaviors": {"a": {"hold_s": 1, "bands": {"speed": {"hi": 1}}}}}', "unknown metric"),
        ('{"behaviors": {"a": {"hold_s": 1, "bands": {"scatter": {"lo": 2, "hi": 1}}}}}', "lo <= hi"),
        ('{"behaviors": {"a": {"hold_s": null, "bands": {"scatter": {"hi": 1}}}}}', "hold_s"),
        ('{"behaviors": {"a": {"hold_s": 1, "bands": {"scatter": {"hi": "x"}}}}}', "number"),
        ('{"behaviors": {"a": {"bands": {"scatter": {"hi": 1}}}}}', "hold_s"),
        ('{"behaviors": {"a": {"hold_s": 1, "bands": {}}}, "extra": 1}', "unknown key"),
        ('{"format": "v0", "behaviors": {}}', "format"),
    ],
)
def test_invalid_bands_files(tmp_path, text, needle):
    p = tmp_path / "bad.json"
    p.write_text(text)
    with pytest.raises(UserError) as err:
        load_bands(str(p))
    assert needle in str(err.value) and str(p) in str(err.value)
    assert "\n" not in str(err.value)


def test_missing_bands_file(tmp_path):
    with pytest.raises(UserError, match="not found"):
        load_bands(str(tmp_path / "nope.json"))


def test_unknown_behavior_is_a_user_error():
    with pytest.raises(UserError, match="dispersal"):
        ConvergenceDetector(BANDS, "dispersal")
    assert "dispersal" not in BANDS and "aggregation" in BANDS


# ---------------------------------------------------------------- detector


def test_enters_and_holds():
    t = np.arange(0, 10.01, 0.1)
    s = np.where(t < 3.0 - 1e-9, 0.3, 0.01)
    det, flags = stream(t, s)
    assert det.t_gt_s == pytest.approx(3.0)
    first_true = t[flags.index(True)]
    assert first_true == pytest.approx(5.0)  # established after hold_s = 2 s, with float sample times
    assert detect_convergence(t, {"scatter": s}, BANDS, "aggregation") == pytest.approx(3.0)


def test_dip_restarts_the_wait_and_result_is_final():
    t = np.arange(0, 20.01, 0.5)
    s = np.full(t.shape, 0.01)
    s[(t >= 1.5) & (t < 2.0)] = 0.3  # dip before the 2 s hold is complete
    s[t >= 10] = 0.3  # leaving the band after t_GT changes nothing
    det, flags = stream(t, s)
    assert det.t_gt_s == 2.0
    assert all(flags[int(4 / 0.5):])
    assert detect_convergence(t, {"scatter": s}, BANDS, "aggregation") == 2.0


def test_never_held_long_enough():
    t = np.arange(0, 10.01, 1.0)
    s = np.where(t >= 9, 0.01, 0.3)  # inside only for the last 1 s of data
    det, _ = stream(t, s)
    assert det.t_gt_s is None
    assert detect_convergence(t, {"scatter": s}, BANDS, "aggregation") is None
    assert detect_convergence(t, {"scatter": s}, BANDS, "aggregation", hold_s=1.0) == 9.0


def test_hold_zero_and_nan():
    t = np.array([0.0, 1.0, 2.0])
    s = np.array([np.nan, 0.01, 0.01])
    det, flags = stream(t, s, hold_s=0.0)
    assert flags == [False, True, True] and det.t_gt_s == 1.0


def test_abs_band_accepts_both_turning_directions():
    det = ConvergenceDetector(BANDS, "cyclic_pursuit")
    for k in range(30):
        det.update(k * 0.1, values(0.2, gr=-0.05))
    assert det.t_gt_s == 0.0


def test_out_of_order_samples_are_rejected():
    det = ConvergenceDetector(BANDS, "aggregation")
    det.update(1.0, values(0.3))
    with pytest.raises(ValueError):
        det.update(0.5, values(0.3))


@given(
    st.lists(st.tuples(st.sampled_from([0.05, 0.1, 0.25, 1.0]), st.booleans()), min_size=1, max_size=80),
    st.sampled_from([0.0, 0.3, 1.0, 2.0, 3.5]),
)
def test_streaming_equals_offline(steps, hold_s):
    t = np.cumsum([dt for dt, _ in steps]) - steps[0][0]
    s = np.array([0.01 if inside else 0.5 for _, inside in steps])
    det, flags = stream(t, s, hold_s=hold_s)
    offline = detect_convergence(t, {"scatter": s}, BANDS, "aggregation", hold_s=hold_s)
    assert det.t_gt_s == offline
    # Brute force: the earliest inside sample a whose run of inside samples lasts hold_s.
    expect = None
    for a in range(len(t)):
        if s[a] > 0.05 or (a > 0 and s[a - 1] <= 0.05):
            continue
        b = a
        while b + 1 < len(t) and s[b + 1] <= 0.05:
            b += 1
        if t[b] - t[a] >= hold_s - 1e-9:
            expect = t[a]
            break
    assert offline == expect
    # Once established the streaming flag stays up.
    if True in flags:
        assert all(flags[flags.index(True):])


def test_first_hold_shapes():
    with pytest.raises(ValueError):
        first_hold(np.zeros(3), np.zeros(2, bool), 1.0)
    assert first_hold(np.arange(3.0), np.zeros(3, bool), 0.0) is None


# ---------------------------------------------------------------- columns and segments


def test_converged_mask():
    t = np.arange(0, 5.0, 1.0)
    np.testing.assert_array_equal(converged_mask(t, None), [0, 0, 0, 0, 0])
    np.testing.assert_array_equal(converged_mask(t, 2.0), [0, 0, 1, 1, 1])
    np.testing.assert_array_equal(converged_mask(t, 1.0, end_s=3.0), [0, 1, 1, 0, 0])
    assert converged_mask(t, 2.0).dtype == np.int8


def test_segments():
    t = np.arange(0, 30.01, 0.5)
    scatter = np.where(t < 15, np.where(t >= 4, 0.01, 0.2), np.where(t >= 20, 0.2, 0.01))
    gr = np.where(t >= 20, 0.05, 0.0)
    metrics = {"scatter": scatter, "group_rotation": gr}
    segs = [
        {"behavior": "aggregation", "start_s": 0.0, "end_s": 12.0},
        {"behavior": None, "start_s": 12.0, "end_s": 15.0},
        {"behavior": "cyclic_pursuit", "start_s": 15.0, "end_s": 30.0},
    ]
    got = segment_convergence(t, metrics, BANDS, segs)
    assert got == [4.0, None, 20.0]
    for seg, tg in zip(segs, got):
        seg["t_gt_s"] = tg
    mask = segments_converged_mask(t, segs)
    np.testing.assert_array_equal(mask, ((t >= 4) & (t < 12)) | (t >= 20))


def test_named_shipped_bands_load_and_cover_the_three_behaviors():
    from syncsbc.core.bands import SHIPPED_BANDS

    assert {"robots-5", "robots-16", "robots-100", "robots-1000"} <= set(SHIPPED_BANDS)
    for name in SHIPPED_BANDS:
        b = load_bands(f"builtin:{name}")
        # 1000 and 10,000 robots were fitted on dispersal only (docs/metrics.md)
        want = {"dispersal"} if name in ("robots-1000", "robots-10000") else {"aggregation", "cyclic_pursuit", "dispersal"}
        assert set(b.behaviors) >= want, name
    # a bigger pile is looser: the 16-robot aggregation band admits more scatter than the 8-robot one
    assert (load_bands("builtin:robots-16")["aggregation"].bands["scatter"].hi
            > load_bands("builtin")["aggregation"].bands["scatter"].hi)


def test_unknown_named_bands_is_a_one_line_user_error():
    with pytest.raises(UserError, match="no shipped bands named 'robots-7'.*robots-16"):
        load_bands("builtin:robots-7")
