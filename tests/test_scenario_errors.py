"""Every bad scenario gives one ScenarioError line: file: yaml.path: found; allowed."""

from __future__ import annotations

import copy
import re
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from formation_ctrl.scenario import ScenarioError, load_scenario, load_scenario_text

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "scenarios" / "paper_fig4.yaml"
BASE = yaml.safe_load(PAPER.read_text())
TEXT = PAPER.read_text()


def _text(edit) -> str:
    data = copy.deepcopy(BASE)
    edit(data)
    return yaml.safe_dump(data, sort_keys=False)


def _error(text: str) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(text, "scenarios/bad.yaml", PAPER.parent).resolve()
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("scenarios/bad.yaml: ")
    return info.value


def _set(path: str, value):
    keys = path.split(".")

    def edit(data):
        node = data
        for key in keys[:-1]:
            node = node.setdefault(key, {})
        node[keys[-1]] = value

    return edit


def _drop(path: str):
    keys = path.split(".")

    def edit(data):
        node = data
        for key in keys[:-1]:
            node = node[key]
        del node[keys[-1]]

    return edit


TEN = [[10.0 * i, 0.0] for i in range(10)]
CASES = {
    # (text, yaml path, found, allowed), found / allowed as regular expressions
    "not yaml": ("a: [1, 2\n", "<top>", "not valid YAML", "YAML mapping"),
    "empty": ("", "<top>", "an empty file", "YAML mapping"),
    "only a comment": ("# nothing\n", "<top>", "an empty file", "YAML mapping"),
    "not a mapping": ("- 1\n- 2\n", "<top>", "a YAML list", "YAML mapping"),
    "a scalar": ("42\n", "<top>", "a YAML int", "YAML mapping"),
    "duplicate key": (TEXT + "seed: 3\n", "<top>", "duplicate key 'seed'", "each key once"),
    "unknown top key": (
        _text(_set("horizn", 5.0)),
        "horizn",
        "unknown key 'horizn'",
        "did you mean 'horizon'\\?",
    ),
    "misspelt required key": (
        TEXT.replace("horizon: 60.0", "horizonn: 60.0"),
        "horizonn",
        "unknown key 'horizonn'",
        "did you mean 'horizon'\\?",
    ),
    "unknown team key": (
        _text(_set("team.R_loo", 1.0)),
        "team.R_loo",
        "unknown key",
        "did you mean 'R_lo'\\?",
    ),
    "unknown deep key": (
        _text(_set("plant.mujoco.time_step", 0.01)),
        "plant.mujoco.time_step",
        "unknown key",
        "did you mean 'timestep'\\?",
    ),
    "unknown reference key": (
        _text(_set("reference.amplitde", 1.0)),
        "reference.amplitde",
        "unknown key",
        "did you mean 'amplitude'\\?",
    ),
    "unknown generator key": (
        _text(_set("team.positions.outer", 1.0)),
        "team.positions.outer",
        "unknown key",
        "did you mean 'outer_radius'\\?",
    ),
    "unknown fault key": (
        _text(_set("faults.nan_", "stop")),
        "faults.nan_",
        "unknown key",
        "did you mean 'nan'\\?",
    ),
    "offset of 3 numbers": (
        _text(_set("formation.offsets", [[0, 0, 1], *TEN[1:]])),
        "formation.offsets[0]",
        "3 items",
        "at most 2",
    ),
    "string gain": (_text(_set("gains.k0", "fast")), "gains.k0", "found 'fast'", "a number"),
    "numeric string": (_text(_set("gains.k", "2")), "gains.k", "found '2'", "a number"),
    "bool as number": (_text(_set("gains.k0", True)), "gains.k0", "found True", "a number"),
    "float count": (_text(_set("team.count", 10.5)), "team.count", "found 10.5", "an integer"),
    "mapping for a list": (
        _text(_set("team.omega0", {"a": 1})),
        "team.omega0",
        "found a mapping",
        "a list",
    ),
    "nan": (TEXT.replace("k0: 0.1 ", "k0: .nan "), "gains.k0", "found nan", "finite"),
    "inf": (TEXT.replace("horizon: 60.0", "horizon: .inf"), "horizon", "found inf", "finite"),
    "1e400": (TEXT.replace("horizon: 60.0", "horizon: 1e400"), "horizon", "found inf", "finite"),
    "-1e400 in a list": (
        TEXT.replace("omega0: [0.0, 0.0]", "omega0: [-1e400, 0.0]"),
        "team.omega0[0]",
        "found -inf",
        "finite",
    ),
    "negative radius": (_text(_set("team.R_lo", -1.0)), "team.R_lo", "found -1.0", "> 0"),
    "zero radius": (_text(_set("team.R_hi", 0.0)), "team.R_hi", "found 0.0", "> 0"),
    "negative radius in a list": (
        _text(_set("team.R_lo", [1.8] * 9 + [-1.8])),
        "team.R_lo[9]",
        "found -1.8",
        "> 0",
    ),
    "zero timestep": (
        _text(_set("plant.mujoco.timestep", 0.0)),
        "plant.mujoco.timestep",
        "found 0.0",
        "> 0",
    ),
    "negative control period": (
        _text(_set("control_dt", -0.002)),
        "control_dt",
        "found -0.002",
        "> 0",
    ),
    "negative horizon": (_text(_set("horizon", -1.0)), "horizon", "found -1.0", "> 0"),
    "zero horizon": (_text(_set("horizon", 0)), "horizon", "found 0", "> 0"),
    "zero polygon radius": (
        _text(_set("formation.offsets.radius", 0.0)),
        "formation.offsets.radius",
        "found 0.0",
        "> 0",
    ),
    "negative gain": (_text(_set("gains.k", -2.0)), "gains.k", "found -2.0", "> 0"),
    "R_lo >= R_hi": (
        _text(_set("team.R_lo", 5.0)),
        "team.R_lo",
        "R_lo = 5 m >= R_hi = 5 m",
        "Assumption 1.1",
    ),
    "offsets violate (10)": (
        _text(_set("formation.offsets.radius", 3.0)),
        "formation.offsets",
        r"\|\|l_\d - l_\d\|\| = 1.8541 m",
        r"eq\. \(10\).*3\.6 m",
    ),
    "offsets closer than b_ij": (
        _text(_set("formation.offsets.radius", 7.0)),
        "formation.offsets",
        r"< b_ij = 5 m",
        r"b_ij <= \|\|q_ijd\|\|",
    ),
    "poses violate (7)": (
        _text(_set("team.positions.inner_radius", 8.5)),
        "team.positions",
        "robots 1 and 7 start 0.5 m apart",
        r"eq\. \(7\).*3\.6 m",
    ),
    "explicit poses violate (7)": (
        _text(
            _set("team.positions", [[0.0, 0.0], [3.0, 0.0]] + [[10.0 * i, 50.0] for i in range(8)])
        ),
        "team.positions",
        "robots 0 and 1 start 3 m apart",
        r"eq\. \(7\)",
    ),
    "pose inside the barrier": (
        _text(lambda d: d["gains"].update(a_ij=4.5, b_ij=5.0)),
        "team.positions",
        "start",
        r"eq\. \(22\).*a_ij = 4\.5",
    ),
    "k0 violates (26)": (
        _text(_set("gains.k0", 0.2)),
        "gains.k0",
        "found 0.2",
        r"condition \(26\).*0\.11254",
    ),
    "k0 at the bound of (26)": (
        _text(_set("gains.k0", 1.0 / (2.0 * 3.141592653589793 / 2.0 * 2.0 * 2.0**0.5))),
        "gains.k0",
        "found",
        r"condition \(26\)",
    ),
    "u_od < 0 (9)": (
        _text(_set("reference.s_dot", -2.0)),
        "reference.s_dot",
        "found -2.0",
        r"condition 9",
    ),
    "u_od = 0 (9)": (
        _text(_set("reference.s_dot", 0.0)),
        "reference.s_dot",
        "found 0.0",
        r"condition 9",
    ),
    "line speed 0 (9)": (
        _text(_set("reference", {"kind": "line", "speed": 0.0})),
        "reference.speed",
        "found 0.0",
        r"condition 9",
    ),
    "p < 3": (_text(_set("gains.p", 2)), "gains.p", "found 2", r"eq\. \(22\).*p >= 3"),
    "p with smooth bump": (
        _text(lambda d: d["gains"].update(bump="smooth", p=4)),
        "gains.p",
        "smooth",
        "null",
    ),
    "a_ij >= b_ij": (
        _text(lambda d: d["gains"].update(a_ij=5.0, b_ij=5.0)),
        "gains.a_ij",
        "a_ij = 5 m >= b_ij = 5 m",
        "a_ij < b_ij",
    ),
    "a_ij < R_lo_i + R_lo_j": (
        _text(_set("gains.a_ij", 3.0)),
        "gains.a_ij",
        "a_ij = 3 m",
        r"R_lo_i \+ R_lo_j = 3\.6",
    ),
    "b_ij > R_hi": (
        _text(_set("gains.b_ij", 6.0)),
        "gains.b_ij",
        "b_ij = 6 m",
        r"min\(R_hi_i, R_hi_j\) = 5",
    ),
    "asymmetric a_ij": (
        _text(_set("gains.a_ij", [[3.6, 4.0] + [3.6] * 8] + [[3.6] * 10] * 9)),
        "gains.a_ij[0][1]",
        r"4\.0 but \[1\]\[0\] is 3\.6",
        "symmetric",
    ),
    "a_ij of the wrong shape": (
        _text(_set("gains.a_ij", [[3.6] * 10] * 9)),
        "gains.a_ij",
        "9 rows",
        "N x N matrix with N = 10",
    ),
    "model missing": (
        _text(_set("team.model", "nope/nope.xml")),
        "team.model",
        "no model file 'nope/nope.xml'",
        "MJCF",
    ),
    "model not MJCF/URDF": (
        _text(_set("team.model", str(REPO / "pyproject.toml"))),
        "team.model",
        "suffix '.toml'",
        "MJCF",
    ),
    "count != offsets": (
        _text(_set("formation.offsets", [[0, 0], [10, 0]])),
        "formation.offsets",
        "2 points",
        "team.count = 10",
    ),
    "count != positions": (
        _text(_set("team.positions", [[0, 0], [10, 0]])),
        "team.positions",
        "2 points",
        "team.count = 10",
    ),
    "count != R_lo list": (
        _text(_set("team.R_lo", [1.8] * 9)),
        "team.R_lo",
        "9 values",
        "team.count = 10",
    ),
    "duplicate names": (
        _text(_set("team.names", ["a", "b"] * 5)),
        "team.names[2]",
        "'a' again",
        "unique",
    ),
    "10^7 robots": (_text(_set("team.count", 10**7)), "team.count", "found 10000000", "<= 10000"),
    "10^9 s horizon": (
        _text(_set("horizon", 1e9)),
        "horizon",
        "found 1000000000.0",
        "<= 1000000.0",
    ),
    "missing section": (_text(_drop("gains")), "gains", "missing", "required"),
    "missing key": (_text(_drop("gains.k0")), "gains.k0", "missing", "required"),
    "unknown reference kind": (
        _text(_set("reference.kind", "spiral")),
        "reference.kind",
        "found 'spiral'",
        "sinusoid",
    ),
    "unknown generator": (
        _text(_set("team.positions.generator", "hex")),
        "team.positions.generator",
        "found 'hex'",
        "paper_rings",
    ),
    "unknown plant": (
        _text(_set("plant.kind", "gazebo")),
        "plant.kind",
        "found 'gazebo'",
        "'mujoco', 'ideal' or 'mujoco_planar'",
    ),
    "unknown policy": (
        _text(_set("faults.contact", "ignore")),
        "faults.contact",
        "found 'ignore'",
        "'stop' or 'record'",
    ),
    "theta_hat0 of 7 numbers": (
        _text(_set("team.theta_hat0", {"values": [1.0] * 7})),
        "team.theta_hat0.values",
        "7 items",
        "at least 8",
    ),
    "theta_hat0 twice": (
        _text(_set("team.theta_hat0", {"fraction": 1.0, "values": [1.0] * 8})),
        "team.theta_hat0",
        "both",
        "exactly one",
    ),
    "L not positive definite": (
        _text(_set("gains.L", [[1.0, 2.0], [2.0, 1.0]])),
        "gains.L",
        "eigenvalue -1",
        "positive-definite",
    ),
    "explicit headings without values": (
        _text(_set("team.headings", {"mode": "explicit"})),
        "team.headings.values",
        "missing",
        "explicit",
    ),
    "control period not a multiple": (
        _text(_set("control_dt", 0.003)),
        "control_dt",
        "0.003",
        "multiple",
    ),
    "period with continuous ideal": (
        _text(lambda d: d.update(control_dt=0.002, plant={"kind": "ideal"})),
        "control_dt",
        "continuous",
        "sampled",
    ),
    "loss probability 1": (
        _text(_set("sensing", {"loss_probability": 1.0})),
        "sensing.loss_probability",
        "found 1.0",
        "< 1",
    ),
    "projection lower > upper": (
        _text(_set("adaptation.projection", {"lower": [1.0] * 8, "upper": [0.0] * 8})),
        "adaptation.projection.lower[0]",
        ">= upper",
        "lower < upper",
    ),
    "team not a mapping": (_text(_set("team", 3)), "team", "found 3", "a mapping"),
}


def test_xml_that_is_not_mjcf_and_mjcf_that_does_not_compile(tmp_path):
    (tmp_path / "page.xml").write_text("<html><body>not a robot</body></html>\n")
    err = _error(_text(_set("team.model", str(tmp_path / "page.xml"))))
    assert err.loc == ("team", "model") and "root <html>" in err.found
    (tmp_path / "broken.xml").write_text("<mujoco><worldbody><body><geom/></body></worldbody>")
    err = _error(_text(_set("team.model", str(tmp_path / "broken.xml"))))
    assert err.loc == ("team", "model") and "not readable XML" in err.found
    (tmp_path / "nowheels.xml").write_text(
        '<mujoco><worldbody><body><freejoint/><geom size="1"/></body></worldbody></mujoco>'
    )
    err = _error(_text(_set("team.model", str(tmp_path / "nowheels.xml"))))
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
    err = _error(_text(_set("record.zzzzqqq", 1)))
    assert err.allowed.startswith("allowed keys: ") and "rate" in err.allowed


# --- property: mutated valid scenarios either load or fail with one clean line ----------

VALID = [yaml.safe_load(p.read_text()) for p in sorted((REPO / "scenarios").glob("*.yaml"))]


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _paths(value, (*prefix, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from _paths(value, (*prefix, i))


WEIRD = st.one_of(
    st.none(), st.booleans(), st.integers(-10**12, 10**12), st.text(max_size=8),
    st.floats(allow_nan=True, allow_infinity=True), st.lists(st.floats(-50, 50), max_size=4),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
    st.sampled_from([[0.0, 0.0], [[1.0, 2.0]], 1e-300, -0.0, 1e300, "model", "drawn"]),
)  # fmt: skip


@st.composite
def mutated(draw):
    data = copy.deepcopy(draw(st.sampled_from(VALID)))
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(data) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = data
        for key in path[:-1]:
            parent = parent[key]
        last = path[-1]
        action = draw(st.sampled_from(["delete", "rename", "retype", "perturb"]))
        if action == "delete":
            del parent[last]
        elif action == "rename" and isinstance(last, str):
            parent[last + draw(st.sampled_from(["_", "x", "s"]))] = parent.pop(last)
        elif (
            action == "perturb"
            and isinstance(parent[last], int | float)
            and not isinstance(parent[last], bool)
        ):
            parent[last] = parent[last] * draw(st.sampled_from([-1.0, 0.0, 0.5, 2.0, 1e6])) + draw(
                st.floats(-3, 3)
            )
        else:  # a copy: sampled_from hands out the same list objects every time
            parent[last] = copy.deepcopy(draw(WEIRD))
    return yaml.safe_dump(data)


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
    err = _error(_text(_set("formation.offsets.columns", 3)))
    assert err.loc == ("formation", "offsets", "columns")
    assert err.allowed == "allowed keys: center, generator, radius"
    err = _error(_text(_set("reference.radius", 3.0)))
    assert err.allowed == "allowed keys: amplitude, kind, s0, s_dot, wavenumber"


def test_keys_that_are_not_strings_are_named_with_their_path():
    err = _error(_text(lambda d: d["team"].update({1: 2})))
    assert err.loc == ("team",) and err.found == "a key 1 that is not a string"
    err = _error(_text(lambda d: d["plant"]["mujoco"].update({True: 2})))
    assert err.loc == ("plant", "mujoco") and "True" in err.found


def test_a_recursive_alias_is_one_line_not_a_hang():
    """``&x [*x]`` makes a list that contains itself: refused with its path, at once."""
    err = _error(_text(lambda d: None) + "extra: &x [1, *x]\n")
    assert err.loc == ("extra", 1) and "recursive alias" in err.found
    err = _error(_text(lambda d: None) + "extra: &m {a: {b: *m}}\n")  # PyYAML refuses it
    assert err.loc == () and "recursive node" in err.found


def test_shared_aliases_are_walked_once_and_accepted():
    """An anchor used twice is an ordinary value (the scenario loads as without it), and a
    chain of aliases that doubles at every level (a 'billion laughs') is walked once per
    distinct value, not once per path: it fails on its unknown key at once."""
    text = _text(lambda d: None).replace("  R_lo: 1.8", "  R_lo: &r 1.8\n  R_hi_copy_of_lo: *r", 1)
    assert "R_hi_copy_of_lo" in _error(text).found
    levels = "".join(f"l{k}: &l{k} [*l{k - 1}, *l{k - 1}]\n" for k in range(1, 40))
    err = _error(_text(lambda d: None) + "l0: &l0 [1]\n" + levels)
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
