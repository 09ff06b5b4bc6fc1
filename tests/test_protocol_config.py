"""The scenario's ``protocol`` section mirrors the stacks' parameters and the authors' defaults."""

import dataclasses

import pytest

from syncsbc.errors import UserError
from syncsbc.protocols import ESI, make_stack
from syncsbc.protocols.stack import StackParams
from syncsbc.scenario import scenario_from_dict
from syncsbc.scenario.protocol import ProtocolConfig


def test_fields_and_defaults_match_the_stack_parameters():
    names = set(ProtocolConfig.model_fields) - {"stack", "params"}
    assert names == set(StackParams.names())
    cfg = ProtocolConfig()
    for f in dataclasses.fields(StackParams):
        assert getattr(cfg, f.name) == f.default, f.name
    assert all(ProtocolConfig.model_fields[n].description for n in names)


def test_authors_values_are_the_defaults():
    cfg = ProtocolConfig()
    authors = dict(step_s=0.5, gossip_roll_s=0.8, gossip_merge_s=0.25, quiet_check_s=0.4, esb_quiet_s=3.0,
                   ibs_quiet_s=2.0, ibs_stable_s=1.0, tau=0.616, rho=5.76, hyst=5, sigma=0.02211,
                   alpha_start=0.05, alpha_end=0.4, alpha_ramp_steps=150, ewma_init="zero")
    assert {k: getattr(cfg, k) for k in authors} == authors


def test_scenario_section_builds_stacks():
    sc = scenario_from_dict({"protocol": {"stack": "ESI", "sigma": 0.0, "ibs_quiet_s": 1.5}})
    robot = make_stack(sc.protocol, 4, 3)
    assert isinstance(robot, ESI) and robot.params.sigma == 0.0 and robot.params.ibs_quiet_s == 1.5
    assert scenario_from_dict({}).protocol.stack == "esb"
    assert scenario_from_dict({"protocol": {"stack": "pkg.mod:Cls", "params": {"k": 1}}}).protocol.params == {"k": 1}


@pytest.mark.parametrize(
    "section, fragment",
    [({"stack": "nope"}, "protocol.stack"), ({"sgma": 1}, "protocol.sgma"), ({"hyst": 0}, "protocol.hyst"),
     ({"stack": "esb", "params": {"a": 1}}, "params"), ({"stack": ":X"}, "module:Class"),
     ({"alpha_end": 1.5}, "alpha_end"), ({"ewma_init": "last"}, "ewma_init")],
)
def test_errors_name_the_field(section, fragment):
    with pytest.raises(UserError, match=fragment):
        scenario_from_dict({"protocol": section})
