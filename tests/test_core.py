"""The ground floor's declared facts agree with what the project ships and runs."""

from __future__ import annotations

import json
from importlib import resources

from syncsbc.core.bands import BANDS_FOLDER, DEFAULT_BANDS_FILE, SHIPPED_BANDS, shipped_name, unknown_named_bands
from syncsbc.core.classes import CLASSES
from syncsbc.core.controllers import KNOWN_CONTROLLERS, known_id


def test_shipped_band_names_are_the_files():
    measure = resources.files("syncsbc.measure")
    files = sorted(p.name for p in measure.joinpath(BANDS_FOLDER).iterdir() if p.name.endswith(".json"))
    assert files == sorted(f"{name}.json" for name in SHIPPED_BANDS)
    assert list(SHIPPED_BANDS) == sorted(SHIPPED_BANDS)
    default = json.loads(measure.joinpath(DEFAULT_BANDS_FILE).read_text(encoding="utf-8"))
    assert set(default["behaviors"]) == set(CLASSES)


def test_named_band_specs():
    assert shipped_name("builtin:robots-16") == "robots-16" and shipped_name("builtin") is None
    assert shipped_name("runs/bands.json") is None
    assert unknown_named_bands("builtin:robots-16") is None and unknown_named_bands("my.json") is None
    assert "robots-7" in unknown_named_bands("builtin:robots-7")


def test_known_controllers_cover_every_class_three_times():
    behaviors = [c.behavior for c in KNOWN_CONTROLLERS.values()]
    assert sorted(set(behaviors)) == sorted(CLASSES) and all(behaviors.count(b) == 3 for b in CLASSES)
    assert all(name == c.name for name, c in KNOWN_CONTROLLERS.items())
    assert known_id(" d2 ") == "D2" and known_id("X9") is None
