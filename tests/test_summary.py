"""summary.json as typed blocks: one serializer, one loader, the published schema, the one JSON rule."""

from __future__ import annotations

import json

import jsonschema
import numpy as np
import pytest

import syncsbc
from syncsbc.cli import main
from syncsbc.core.jsonable import jsonable
from syncsbc.errors import UserError
from syncsbc.measure.summary import Summary, SyncSegment, json_schema

TINY = ["robots.count=4", "duration_s=6", "classifier.model=oracle", "protocol.stack=esb", "output.tof_stream=false"]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return syncsbc.simulate(syncsbc.load_scenario(None, overrides=TINY)).write(tmp_path_factory.mktemp("run"))


def _measured(t_gt_key: str = "t_gt_s") -> dict:
    seg = {"behavior": "dispersal", "start_s": 0.0, "n_robots": 2, "true_class": 2, t_gt_key: 9.5, "t_end": 30.0,
           "t_b": [10.0, None], "t_star": [11.0, None], "concluded": 1, "delta_s": 19.0, "delta_censored": True,
           "convergence_s": None, "formation_delay_s": [0.5, None], "swarm_formation_delay_s": None,
           "false_positives": 0, "sync_false_positives": 0, "wrong_sync": 0, "messages_total": {"state": 4},
           "messages_until_convergence": {"state": 4}, "bytes_total": 48, "bytes_until_convergence": 48}
    return {"seed": 1, "robots": 2, "duration_s": 30.0, "wall_time_s": 0.1, "real_time_factor": 300.0, "t_gt_s": 9.5,
            "segments": [{"behavior": "dispersal", "controller": "D1", "step": 0, "start_s": 0.0, "end_s": 30.0,
                          "t_gt_s": 9.5}], "sync": {**seg, "segments": [seg]}}


def test_a_written_summary_loads_and_writes_back_byte_for_byte(run_dir):
    text = (run_dir / "summary.json").read_text()
    summary = Summary.from_json(json.loads(text))
    assert summary.dumps() == text
    assert summary.robots == 4 and summary.protocol == "esb" and summary.messages.sent > 0
    assert summary.sync.n_robots == 4 and summary.groups.radius_m > 0


def test_the_schema_validates_real_and_measured_summaries_and_rejects_wrong_types(run_dir):
    schema = json_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    jsonschema.validate(json.loads((run_dir / "summary.json").read_text()), schema)
    jsonschema.validate(_measured(), schema)
    bad = _measured()
    bad["sync"]["segments"][0]["delta_s"] = "late"
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, schema)
    with pytest.raises(jsonschema.ValidationError):  # a field syncsbc always writes
        jsonschema.validate({"seed": 1}, schema)


def test_measured_and_unmeasured_segments_both_write_t_gt_s():
    summary = Summary.from_json(_measured())
    out = summary.to_json()
    assert out["sync"]["t_gt_s"] == 9.5 and "t_gt" not in out["sync"]
    assert out["sync"]["segments"][0]["t_gt_s"] == 9.5
    unmeasured = SyncSegment.unmeasured("aggregation", 4.0, 8).to_json()
    assert unmeasured == {"behavior": "aggregation", "start_s": 4.0, "t_gt_s": None, "concluded": 0, "n_robots": 8,
                          "delta_s": None}


def test_older_files_load_their_t_gt_key_and_partial_files_load_with_defaults():
    old = Summary.from_json(_measured("t_gt"))
    assert old.sync.t_gt_s == 9.5 and old.sync.segments[0].t_gt_s == 9.5
    partial = Summary.from_json({"seed": 3, "t_gt_s": None, "segments": [{"behavior": "dispersal", "end_s": 5.0}]})
    assert partial.sync is None and partial.segments[0].start_s == 0.0 and partial.switches == []
    assert "sync" not in partial.to_json()  # protocol blocks are left out when absent


def test_a_wrongly_typed_field_is_one_user_error_naming_it():
    with pytest.raises(UserError, match=r"sync\.delta_s") as exc:
        Summary.from_json({"sync": {"delta_s": "soon"}}, source="x/summary.json")
    assert "x/summary.json" in str(exc.value)
    with pytest.raises(UserError, match="JSON object"):
        Summary.from_json([1, 2])


def test_jsonable_is_strict_json():
    value = {"a": np.int64(3), "b": np.float32(0.5), "c": float("nan"), "d": (1, np.inf), "e": {3, 1},
             "f": np.array([1.0, np.nan]), "g": np.bool_(True), 4: None}
    out = jsonable(value)
    assert out == {"a": 3, "b": 0.5, "c": None, "d": [1, None], "e": [1, 3], "f": [1.0, None], "g": True, "4": None}
    assert json.loads(json.dumps(out, allow_nan=False)) == out
    assert type(out["a"]) is int and type(out["g"]) is bool
    with pytest.raises(TypeError, match="object"):
        jsonable(object())


def test_results_schema_command_prints_the_schema(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["results", "schema"])
    assert exc.value.code == 0
    schema = json.loads(capsys.readouterr().out)
    assert schema["title"] == "syncsbc summary.json" and "SyncBlock" in schema["$defs"]
    assert "t_gt_s" in schema["required"]
