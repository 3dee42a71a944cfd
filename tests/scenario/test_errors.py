"""Every bad scenario gives one ScenarioError line: file: yaml.path: found; allowed."""

from __future__ import annotations

import re

import pytest
import yaml
from bad_scenarios import CASES, PAPER, REPO, edited, mutated, set_at
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from formation_ctrl.scenario import ScenarioError, load_scenario, load_scenario_text


def _error(text: str) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(text, "scenarios/bad.yaml", PAPER.parent).resolve()
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("scenarios/bad.yaml: ")
    return info.value


def test_xml_that_is_not_mjcf_and_mjcf_that_does_not_compile(tmp_path):
    (tmp_path / "page.xml").write_text("<html><body>not a robot</body></html>\n")
    err = _error(edited(set_at("team.model", str(tmp_path / "page.xml"))))
    assert err.loc == ("team", "model") and "root <html>" in err.found
    (tmp_path / "broken.xml").write_text("<mujoco><worldbody><body><geom/></body></worldbody>")
    err = _error(edited(set_at("team.model", str(tmp_path / "broken.xml"))))
    assert err.loc == ("team", "model") and "not readable XML" in err.found
    (tmp_path / "nowheels.xml").write_text(
        '<mujoco><worldbody><body><freejoint/><geom size="1"/></body></worldbody></mujoco>'
    )
    err = _error(edited(set_at("team.model", str(tmp_path / "nowheels.xml"))))
    assert "0 wheel hinge joints" in err.found and "two wheel hinges" in err.allowed


@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_bad_input_gives_one_line_with_file_path_found_allowed(case):
    text, loc, found, allowed = CASES[case]
    err = _error(text)
    message = str(err)
    head = f"scenarios/bad.yaml: {loc}: "
    assert message.startswith(head), message
    rest = message[len(head) :]
    assert "; " in rest, message
    assert re.search(found, err.found), message
    assert re.search(allowed, err.allowed), message


def test_missing_file_is_a_scenario_error(tmp_path):
    with pytest.raises(ScenarioError, match=r"nope\.yaml: <top>: no such file"):
        load_scenario(tmp_path / "nope.yaml")
    with pytest.raises(ScenarioError, match="a directory"):
        load_scenario(tmp_path)
    (tmp_path / "bin.yaml").write_bytes(b"\xff\xfe\x00bad")
    with pytest.raises(ScenarioError, match="not UTF-8"):
        load_scenario(tmp_path / "bin.yaml")


def test_unknown_key_without_close_match_lists_the_allowed_keys():
    err = _error(edited(set_at("record.zzzzqqq", 1)))
    assert err.allowed.startswith("allowed keys: ") and "rate" in err.allowed


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_mutated_scenarios_load_or_fail_with_one_scenario_error_line(text):
    try:
        load_scenario_text(text, "m.yaml", PAPER.parent).resolve()
    except ScenarioError as err:
        message = str(err)
        assert "\n" not in message and message.startswith("m.yaml: ")
        assert re.match(r"^m\.yaml: [^:]+: .+; .+$", message), message


@settings(max_examples=100, deadline=None)
@given(st.text(max_size=200))
def test_arbitrary_text_loads_or_fails_with_one_scenario_error_line(text):
    try:
        load_scenario_text(text, "t.yaml", PAPER.parent)
    except ScenarioError as err:
        assert "\n" not in str(err) and str(err).startswith("t.yaml: ")


def test_suggestions_come_from_the_union_member_the_tag_names():
    err = _error(edited(set_at("formation.offsets.columns", 3)))
    assert err.loc == ("formation", "offsets", "columns")
    assert err.allowed == "allowed keys: center, generator, radius"
    err = _error(edited(set_at("reference.radius", 3.0)))
    assert err.allowed == "allowed keys: amplitude, kind, s0, s_dot, wavenumber"


def test_keys_that_are_not_strings_are_named_with_their_path():
    err = _error(edited(lambda d: d["team"].update({1: 2})))
    assert err.loc == ("team",) and err.found == "a key 1 that is not a string"
    err = _error(edited(lambda d: d["plant"]["mujoco"].update({True: 2})))
    assert err.loc == ("plant", "mujoco") and "True" in err.found


def test_a_recursive_alias_is_one_line_not_a_hang():
    """``&x [*x]`` makes a list that contains itself: refused with its path, at once."""
    err = _error(edited(lambda d: None) + "extra: &x [1, *x]\n")
    assert err.loc == ("extra", 1) and "recursive alias" in err.found
    err = _error(edited(lambda d: None) + "extra: &m {a: {b: *m}}\n")  # PyYAML refuses it
    assert err.loc == () and "recursive node" in err.found


def test_shared_aliases_are_walked_once_and_accepted():
    """An anchor used twice is an ordinary value (the scenario loads as without it), and a
    chain of aliases that doubles at every level (a 'billion laughs') is walked once per
    distinct value, not once per path: it fails on its unknown key at once."""
    text = edited(lambda d: None).replace("  R_lo: 1.8", "  R_lo: &r 1.8\n  R_hi_copy_of_lo: *r", 1)
    assert "R_hi_copy_of_lo" in _error(text).found
    levels = "".join(f"l{k}: &l{k} [*l{k - 1}, *l{k - 1}]\n" for k in range(1, 40))
    err = _error(edited(lambda d: None) + "l0: &l0 [1]\n" + levels)
    assert err.loc == ("l0",)


TIMING_REFUSED = {
    "control_dt > horizon": ({"control_dt": 0.6, "horizon": 0.1}, "0.166667 control periods"),
    "not whole ticks": ({"control_dt": 0.01, "horizon": 0.105}, "10.5 control periods"),
    "physics steps": ({"horizon": 0.2001}, "100.05 control periods"),
    "one robot": ({"team.count": 1}, "must be >= 2"),
    "record.series": ({"record.series": ["pose"]}, "unknown key 'series'"),
}


@pytest.mark.parametrize("case", list(TIMING_REFUSED))
def test_accepted_but_wrong_settings_are_refused_by_check_and_run(case, tmp_path, capsys):
    """What ``--check`` accepts, ``run`` runs, and the run ends where it says: a horizon
    of whole control periods (it ended early or late, saying "horizon reached"), at
    least two robots (``--check`` passed one, ``run`` refused it), no ``record.series``
    (validated, never used: every series is recorded)."""
    from conftest import one_line_error, run_cli

    edits, needle = TIMING_REFUSED[case]
    data = yaml.safe_load((REPO / "scenarios" / "smoke.yaml").read_text())
    for path, value in edits.items():
        node = data
        *parents, key = path.split(".")
        for parent in parents:
            node = node[parent]
        node[key] = value
    scenario = tmp_path / "s.yaml"
    scenario.write_text(yaml.safe_dump(data))
    for argv in (["run", scenario, "--check"], ["run", scenario, "-o", tmp_path / "s.rrd"]):
        code, _, err = run_cli(argv, capsys)
        assert needle in one_line_error(code, err)
    assert not (tmp_path / "s.rrd").exists()


def test_the_horizon_override_is_checked_against_the_control_period(tmp_path, capsys):
    from conftest import one_line_error, run_cli

    smoke = REPO / "scenarios" / "smoke.yaml"
    code, _, err = run_cli(["run", smoke, "--check", "--horizon", "0.0031"], capsys)
    assert "1.55 control periods" in one_line_error(code, err)
