"""Checkpoints: both containers round-trip; bad files give one-line UserErrors and are never executed."""

import json

import pytest
import torch

from syncsbc.errors import UserError
from syncsbc.learn.checkpoint import load_checkpoint, make_header, read_header, save_checkpoint
from syncsbc.learn.models import build_model

torch.set_num_threads(1)


def _model_and_header():
    torch.manual_seed(0)
    m = build_model("tcn", width=8).eval()
    h = make_header(m, window=32, stride=4, sample_rate_hz=22.0, mean_m=0.8, std_m=0.4, training={"seed": 0})
    return m, h


@pytest.mark.parametrize("suffix", [".pt", ".safetensors"])
def test_round_trip(tmp_path, suffix):
    m, h = _model_and_header()
    path = save_checkpoint(tmp_path / f"m{suffix}", m, h)
    ck = load_checkpoint(path)
    assert ck.header == json.loads(json.dumps(h))
    assert (ck.window, ck.stride, ck.sample_rate_hz, ck.mean_m, ck.std_m) == (32, 4, 22.0, 0.8, 0.4)
    x = torch.randn(2, 32)
    with torch.no_grad():
        assert torch.equal(m(x), ck.model(x))
    assert not ck.model.training


def test_pt_loads_with_weights_only(tmp_path):
    m, h = _model_and_header()
    obj = torch.load(save_checkpoint(tmp_path / "m.pt", m, h), weights_only=True)
    assert json.loads(obj["syncsbc_header"])["format_version"] == 1
    assert set(obj["state_dict"]) == set(m.state_dict())


@pytest.mark.parametrize("suffix", [".pt", ".safetensors"])
def test_truncated(tmp_path, suffix):
    m, h = _model_and_header()
    path = save_checkpoint(tmp_path / f"m{suffix}", m, h)
    raw = path.read_bytes()
    for cut in (3, 20, len(raw) // 2, len(raw) - 7):
        path.write_bytes(raw[:cut])
        with pytest.raises(UserError) as err:
            load_checkpoint(path)
        assert "\n" not in str(err.value)


def test_missing_garbage_and_other_version(tmp_path):
    with pytest.raises(UserError, match="not found"):
        load_checkpoint(tmp_path / "none.pt")
    (tmp_path / "g.pt").write_bytes(b"\x00garbage" * 50)
    with pytest.raises(UserError, match="truncated or corrupt"):
        load_checkpoint(tmp_path / "g.pt")
    m, h = _model_and_header()
    for suffix in (".pt", ".safetensors"):
        save_checkpoint(tmp_path / f"v{suffix}", m, dict(h, format_version=2))
        with pytest.raises(UserError, match="version 2"):
            read_header(tmp_path / f"v{suffix}")


def test_weights_that_do_not_match_the_config(tmp_path):
    m, h = _model_and_header()
    bad = dict(h, model=dict(h["model"], width=16))
    save_checkpoint(tmp_path / "w.safetensors", m, bad)
    with pytest.raises(UserError, match="do not match"):
        load_checkpoint(tmp_path / "w.safetensors")


class _Exploit:
    def __reduce__(self):
        import pathlib

        return (pathlib.Path.touch, (pathlib.Path(_Exploit.target),))


def test_pickled_code_is_never_run(tmp_path):
    _Exploit.target = str(tmp_path / "pwned")
    path = tmp_path / "evil.pt"
    torch.save({"syncsbc_header": "{}", "state_dict": {"x": _Exploit()}}, path)
    with pytest.raises(UserError):
        load_checkpoint(path)
    assert not (tmp_path / "pwned").exists()
