"""The scenario's ``protocol`` section is generated from the protocols' own parameter declarations:
one section per component a stack reads, the authors' defaults, and an error for anything else."""

import dataclasses
import json
import subprocess
import sys

import pytest

from syncsbc.errors import UserError
from syncsbc.protocols import ESI, make_stack
from syncsbc.protocols.registry import RULES, STACKS, stacks_for
from syncsbc.scenario import dump_scenario, load_scenario, scenario_from_dict
from syncsbc.scenario.protocol import STACK_SECTIONS, component_section, stack_section

VARIANTS = [(rules, name) for rules in RULES for name in sorted(stacks_for(rules))]


@pytest.mark.parametrize("rules, name", VARIANTS)
def test_each_stack_section_holds_exactly_its_components_with_their_defaults(rules, name):
    stack, section = stacks_for(rules)[name], stack_section(name, rules)
    assert list(section.model_fields) == ["stack", "rules", *stack.COMPONENTS]
    built = section()
    assert (built.stack, built.rules) == (name, rules)
    for component, kind in stack.COMPONENTS.items():
        sub = getattr(built, component)
        assert type(sub) is component_section(kind)
        for f in dataclasses.fields(kind):
            assert getattr(sub, f.name) == f.default, f"{component}.{f.name}"
            assert section.model_fields[component].annotation.model_fields[f.name].description
    assert built.components() == {c: dataclasses.asdict(k()) for c, k in stack.COMPONENTS.items()}


def test_authors_values_are_the_defaults():
    p = scenario_from_dict({}).protocol
    assert p.stack == "esb"
    assert (p.consensus.step_s, p.trigger.sigma) == (0.5, 0.02211)
    assert (p.gossip.roll_s, p.gossip.merge_s, p.gossip.check_s, p.gossip.quiet_s) == (0.8, 0.25, 0.4, 3.0)
    assert (p.belief.tau, p.belief.rho, p.belief.hyst) == (0.616, 5.76, 5)
    assert (p.smoothing.alpha_start, p.smoothing.alpha_end, p.smoothing.ramp_steps, p.smoothing.init) == (0.05, 0.4, 150, "zero")
    esi = scenario_from_dict({"protocol": {"stack": "esi"}}).protocol
    assert (esi.ibs.quiet_s, esi.ibs.stable_s) == (2.0, 1.0)


def test_scenario_section_builds_stacks():
    sc = scenario_from_dict({"protocol": {"stack": "ESI", "trigger": {"sigma": 0.0}, "ibs": {"quiet_s": 1.5}}})
    robot = make_stack(sc.protocol, 4, 3)
    assert isinstance(robot, ESI) and robot.params.trigger.sigma == 0.0 and robot.params.ibs.quiet_s == 1.5
    assert robot.params.ibs.stable_s == 1.0  # unset parameters keep their defaults
    assert scenario_from_dict({"protocol": {"stack": "NONE"}}).protocol.stack == "none"


@pytest.mark.parametrize(
    "section, fragment",
    [
        ({"stack": "nope"}, "protocol.stack: unknown stack 'nope'"),
        ({"trigger": {"sgma": 1}}, "protocol.trigger.sgma: unknown key"),
        ({"belief": {"hyst": 0}}, "protocol.belief.hyst"),
        ({"stack": "esb", "params": {"a": 1}}, "protocol.params: only for module:Class"),
        ({"stack": ":X"}, "module:Class"),
        ({"smoothing": {"alpha_end": 1.5}}, "protocol.smoothing.alpha_end"),
        ({"smoothing": {"init": "last"}}, "protocol.smoothing.init"),
        ({"tau": 0.5}, "protocol.tau: unknown key; stack esb reads consensus, smoothing, trigger, belief, gossip, anomaly (tau is belief.tau)"),
    ],
)
def test_errors_name_the_field(section, fragment):
    with pytest.raises(UserError, match=fragment.replace("(", r"\(").replace(")", r"\)")):
        scenario_from_dict({"protocol": section})


@pytest.mark.parametrize(
    "section, fragment",
    [
        ({"stack": "esb", "ibs": {"quiet_s": 1.0}}, "protocol.ibs: not read by stack esb"),
        ({"stack": "esi", "gossip": {"quiet_s": 1.0}}, "protocol.gossip: not read by stack esi"),
        ({"stack": "pure_sh", "anomaly": {"up": 1.0}}, "protocol.anomaly: not read by stack pure_sh"),
        ({"stack": "averaging", "trigger": {"sigma": 0.0}}, "protocol.trigger: not read by stack averaging"),
        ({"stack": "averaging", "belief": {"tau": 0.5}}, "protocol.belief.tau: unknown key"),
        ({"stack": "none", "smoothing": {"init": "first"}}, "protocol.smoothing: not read by stack none"),
    ],
)
def test_a_parameter_the_stack_does_not_read_is_an_error(section, fragment):
    with pytest.raises(UserError, match=fragment):
        scenario_from_dict({"protocol": section})


def test_a_parameter_the_stack_does_not_read_exits_2_with_one_line(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("protocol:\n  stack: esb\n  ibs: {quiet_s: 1.0}\n")
    proc = subprocess.run([sys.executable, "-m", "syncsbc", "scenario", "validate", str(path)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [proc.stderr.strip()] and "Traceback" not in proc.stderr
    assert str(path) in proc.stderr and "protocol.ibs: not read by stack esb" in proc.stderr


def test_the_dump_reloads_and_overrides_reach_nested_parameters(tmp_path):
    sc = load_scenario(None, overrides=["protocol.stack=esi", "protocol.ibs.quiet_s=1.25", "protocol.belief.hyst=2"])
    assert (sc.protocol.ibs.quiet_s, sc.protocol.belief.hyst) == (1.25, 2)
    path = tmp_path / "scenario.yaml"
    path.write_text(dump_scenario(sc))
    assert load_scenario(path) == sc


def test_schema_shows_each_stack_and_component_with_units():
    from syncsbc.scenario import Scenario

    schema = Scenario.model_json_schema()
    defs = schema["$defs"]
    assert {"EsbProtocol", "EsiProtocol", "SampleHoldProtocol", "GossipSection", "IbsSection"} <= set(defs)
    assert set(defs["EsbProtocol"]["properties"]) == {"stack", "rules", *STACKS["esb"].COMPONENTS}
    assert defs["EsbProtocol"]["properties"]["stack"]["const"] == "esb"  # editors tell the stacks apart
    variants = len(STACKS) + len(stacks_for("authors"))
    assert len(schema["properties"]["protocol"]["oneOf"]) == variants + 2  # built-ins (both rule sets), module:Class, none
    assert defs["EsbProtocol"]["properties"]["rules"]["const"] == "ours"
    step = defs["ConsensusSection"]["properties"]["step_s"]
    assert step["unit"] == "s" and "Unit: s." in step["description"] and step["exclusiveMinimum"] == 0
    json.dumps(schema)


def test_rules_default_to_ours_and_are_written_out():
    sc = scenario_from_dict({"protocol": {"stack": "esb"}})
    assert sc.protocol.rules == "ours" and "rules: ours" in dump_scenario(sc)
    assert type(make_stack(sc.protocol, 0, 3)) is STACKS["esb"]


@pytest.mark.parametrize("rules, name", [v for v in VARIANTS if v[0] != "ours"])
def test_a_variant_under_other_rules_builds_from_its_own_section(rules, name):
    sc = scenario_from_dict({"protocol": {"stack": name, "rules": rules}})
    assert type(sc.protocol) is stack_section(name, rules)
    robot = make_stack(sc.protocol, 2, 3)
    assert type(robot) is stacks_for(rules)[name] and robot.robot_id == 2
    assert load_scenario(None, [f"protocol.stack={name}", f"protocol.rules={rules}"]) == sc


def test_rules_without_a_variant_or_unknown_name_protocol_rules(monkeypatch):
    import syncsbc.scenario.protocol as section

    monkeypatch.setitem(section._SECTIONS, "authors", {})  # as for a stack with no authors' variant
    with pytest.raises(UserError, match=r"^<scenario>: protocol\.rules: stack esi has no authors' variant"):
        scenario_from_dict({"protocol": {"stack": "esi", "rules": "authors", "ibs": {"nope": 1}}})
    with pytest.raises(UserError, match=r"protocol\.rules: must be one of ours, authors, got 'theirs'"):
        scenario_from_dict({"protocol": {"stack": "esb", "rules": "theirs"}})
    with pytest.raises(UserError, match=r"protocol\.rules: unknown key"):
        scenario_from_dict({"protocol": {"stack": "none", "rules": "authors"}})


def test_check_refuses_rules_it_cannot_honour_with_one_line():
    for args, fragment in ((["check", "esb", "--rules", "theirs"], "--rules: must be one of ours, authors, all"),
                           (["check", "x:Y", "--rules", "authors"], "--rules: rules 'authors' apply to built-in stacks only")):
        proc = subprocess.run([sys.executable, "-m", "syncsbc", *args], capture_output=True, text=True)
        assert proc.returncode == 2 and fragment in proc.stderr and "Traceback" not in proc.stderr
