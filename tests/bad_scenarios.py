"""Bad scenarios shared by scenario/test_errors.py (loading) and cli/test_bad_input.py
(the same cases through the command): ``CASES`` (name -> text, YAML location, found, allowed
patterns) and the hypothesis strategy ``mutated()`` of valid scenarios broken at random."""

from __future__ import annotations

import copy

import yaml
from conftest import ROOT
from hypothesis import strategies as st

REPO = ROOT
PAPER = REPO / "scenarios" / "paper_fig4.yaml"
BASE = yaml.safe_load(PAPER.read_text())
TEXT = PAPER.read_text()


def edited(edit) -> str:
    data = copy.deepcopy(BASE)
    edit(data)
    return yaml.safe_dump(data, sort_keys=False)


def set_at(path: str, value):
    keys = path.split(".")

    def edit(data):
        node = data
        for key in keys[:-1]:
            node = node.setdefault(key, {})
        node[keys[-1]] = value

    return edit


def drop_at(path: str):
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
        edited(set_at("horizn", 5.0)),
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
        edited(set_at("team.R_loo", 1.0)),
        "team.R_loo",
        "unknown key",
        "did you mean 'R_lo'\\?",
    ),
    "unknown deep key": (
        edited(set_at("plant.mujoco.time_step", 0.01)),
        "plant.mujoco.time_step",
        "unknown key",
        "did you mean 'timestep'\\?",
    ),
    "unknown reference key": (
        edited(set_at("reference.amplitde", 1.0)),
        "reference.amplitde",
        "unknown key",
        "did you mean 'amplitude'\\?",
    ),
    "unknown generator key": (
        edited(set_at("team.positions.outer", 1.0)),
        "team.positions.outer",
        "unknown key",
        "did you mean 'outer_radius'\\?",
    ),
    "unknown fault key": (
        edited(set_at("faults.nan_", "stop")),
        "faults.nan_",
        "unknown key",
        "did you mean 'nan'\\?",
    ),
    "offset of 3 numbers": (
        edited(set_at("formation.offsets", [[0, 0, 1], *TEN[1:]])),
        "formation.offsets[0]",
        "3 items",
        "at most 2",
    ),
    "string gain": (edited(set_at("gains.k0", "fast")), "gains.k0", "found 'fast'", "a number"),
    "numeric string": (edited(set_at("gains.k", "2")), "gains.k", "found '2'", "a number"),
    "bool as number": (edited(set_at("gains.k0", True)), "gains.k0", "found True", "a number"),
    "float count": (edited(set_at("team.count", 10.5)), "team.count", "found 10.5", "an integer"),
    "mapping for a list": (
        edited(set_at("team.omega0", {"a": 1})),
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
    "negative radius": (edited(set_at("team.R_lo", -1.0)), "team.R_lo", "found -1.0", "> 0"),
    "zero radius": (edited(set_at("team.R_hi", 0.0)), "team.R_hi", "found 0.0", "> 0"),
    "negative radius in a list": (
        edited(set_at("team.R_lo", [1.8] * 9 + [-1.8])),
        "team.R_lo[9]",
        "found -1.8",
        "> 0",
    ),
    "zero timestep": (
        edited(set_at("plant.mujoco.timestep", 0.0)),
        "plant.mujoco.timestep",
        "found 0.0",
        "> 0",
    ),
    "negative control period": (
        edited(set_at("control_dt", -0.002)),
        "control_dt",
        "found -0.002",
        "> 0",
    ),
    "negative horizon": (edited(set_at("horizon", -1.0)), "horizon", "found -1.0", "> 0"),
    "zero horizon": (edited(set_at("horizon", 0)), "horizon", "found 0", "> 0"),
    "zero polygon radius": (
        edited(set_at("formation.offsets.radius", 0.0)),
        "formation.offsets.radius",
        "found 0.0",
        "> 0",
    ),
    "negative gain": (edited(set_at("gains.k", -2.0)), "gains.k", "found -2.0", "> 0"),
    "R_lo >= R_hi": (
        edited(set_at("team.R_lo", 5.0)),
        "team.R_lo",
        "R_lo = 5 m >= R_hi = 5 m",
        "Assumption 1.1",
    ),
    "offsets violate (10)": (
        edited(set_at("formation.offsets.radius", 3.0)),
        "formation.offsets",
        r"\|\|l_\d - l_\d\|\| = 1.8541 m",
        r"eq\. \(10\).*3\.6 m",
    ),
    "offsets closer than b_ij": (
        edited(set_at("formation.offsets.radius", 7.0)),
        "formation.offsets",
        r"< b_ij = 5 m",
        r"b_ij <= \|\|q_ijd\|\|",
    ),
    "poses violate (7)": (
        edited(set_at("team.positions.inner_radius", 8.5)),
        "team.positions",
        "robots 1 and 7 start 0.5 m apart",
        r"eq\. \(7\).*3\.6 m",
    ),
    "explicit poses violate (7)": (
        edited(
            set_at(
                "team.positions", [[0.0, 0.0], [3.0, 0.0]] + [[10.0 * i, 50.0] for i in range(8)]
            )
        ),
        "team.positions",
        "robots 0 and 1 start 3 m apart",
        r"eq\. \(7\)",
    ),
    "explicit poses exactly at the bound of (7)": (
        edited(
            set_at(
                "team.positions", [[0.0, 0.0], [3.6, 0.0]] + [[10.0 * i, 50.0] for i in range(8)]
            )
        ),
        "team.positions",
        "robots 0 and 1 start 3.6 m apart",
        r"eq\. \(7\).*3\.6 m",
    ),
    "pose inside the barrier": (
        edited(lambda d: d["gains"].update(a_ij=4.5, b_ij=5.0)),
        "team.positions",
        "start",
        r"eq\. \(22\).*a_ij = 4\.5",
    ),
    "k0 violates (26)": (
        edited(set_at("gains.k0", 0.2)),
        "gains.k0",
        "found 0.2",
        r"condition \(26\).*0\.11254",
    ),
    "k0 at the bound of (26)": (
        edited(set_at("gains.k0", 1.0 / (2.0 * 3.141592653589793 / 2.0 * 2.0 * 2.0**0.5))),
        "gains.k0",
        "found",
        r"condition \(26\)",
    ),
    "u_od < 0 (9)": (
        edited(set_at("reference.s_dot", -2.0)),
        "reference.s_dot",
        "found -2.0",
        r"condition 9",
    ),
    "u_od = 0 (9)": (
        edited(set_at("reference.s_dot", 0.0)),
        "reference.s_dot",
        "found 0.0",
        r"condition 9",
    ),
    "line speed 0 (9)": (
        edited(set_at("reference", {"kind": "line", "speed": 0.0})),
        "reference.speed",
        "found 0.0",
        r"condition 9",
    ),
    "p < 3": (edited(set_at("gains.p", 2)), "gains.p", "found 2", r"eq\. \(22\).*p >= 3"),
    "p with smooth bump": (
        edited(lambda d: d["gains"].update(bump="smooth", p=4)),
        "gains.p",
        "smooth",
        "null",
    ),
    "a_ij >= b_ij": (
        edited(lambda d: d["gains"].update(a_ij=5.0, b_ij=5.0)),
        "gains.a_ij",
        "a_ij = 5 m >= b_ij = 5 m",
        "a_ij < b_ij",
    ),
    "a_ij < R_lo_i + R_lo_j": (
        edited(set_at("gains.a_ij", 3.0)),
        "gains.a_ij",
        "a_ij = 3 m",
        r"R_lo_i \+ R_lo_j = 3\.6",
    ),
    "b_ij > R_hi": (
        edited(set_at("gains.b_ij", 6.0)),
        "gains.b_ij",
        "b_ij = 6 m",
        r"min\(R_hi_i, R_hi_j\) = 5",
    ),
    "asymmetric a_ij": (
        edited(set_at("gains.a_ij", [[3.6, 4.0] + [3.6] * 8] + [[3.6] * 10] * 9)),
        "gains.a_ij[0][1]",
        r"4\.0 but \[1\]\[0\] is 3\.6",
        "symmetric",
    ),
    "a_ij of the wrong shape": (
        edited(set_at("gains.a_ij", [[3.6] * 10] * 9)),
        "gains.a_ij",
        "9 rows",
        "N x N matrix with N = 10",
    ),
    "model missing": (
        edited(set_at("team.model", "nope/nope.xml")),
        "team.model",
        "no model file 'nope/nope.xml'",
        "MJCF",
    ),
    "model not MJCF/URDF": (
        edited(set_at("team.model", str(REPO / "pyproject.toml"))),
        "team.model",
        "suffix '.toml'",
        "MJCF",
    ),
    "count != offsets": (
        edited(set_at("formation.offsets", [[0, 0], [10, 0]])),
        "formation.offsets",
        "2 points",
        "team.count = 10",
    ),
    "count != positions": (
        edited(set_at("team.positions", [[0, 0], [10, 0]])),
        "team.positions",
        "2 points",
        "team.count = 10",
    ),
    "count != R_lo list": (
        edited(set_at("team.R_lo", [1.8] * 9)),
        "team.R_lo",
        "9 values",
        "team.count = 10",
    ),
    "duplicate names": (
        edited(set_at("team.names", ["a", "b"] * 5)),
        "team.names[2]",
        "'a' again",
        "unique",
    ),
    "10^7 robots": (
        edited(set_at("team.count", 10**7)),
        "team.count",
        "found 10000000",
        "<= 10000",
    ),
    "10^9 s horizon": (
        edited(set_at("horizon", 1e9)),
        "horizon",
        "found 1000000000.0",
        "<= 1000000.0",
    ),
    "missing section": (edited(drop_at("gains")), "gains", "missing", "required"),
    "missing key": (edited(drop_at("gains.k0")), "gains.k0", "missing", "required"),
    "unknown reference kind": (
        edited(set_at("reference.kind", "spiral")),
        "reference.kind",
        "found 'spiral'",
        "sinusoid",
    ),
    "unknown generator": (
        edited(set_at("team.positions.generator", "hex")),
        "team.positions.generator",
        "found 'hex'",
        "paper_rings",
    ),
    "unknown plant": (
        edited(set_at("plant.kind", "gazebo")),
        "plant.kind",
        "found 'gazebo'",
        "'mujoco', 'ideal' or 'mujoco_planar'",
    ),
    "unknown policy": (
        edited(set_at("faults.contact", "ignore")),
        "faults.contact",
        "found 'ignore'",
        "'stop' or 'record'",
    ),
    "theta_hat0 of 7 numbers": (
        edited(set_at("team.theta_hat0", {"values": [1.0] * 7})),
        "team.theta_hat0.values",
        "7 items",
        "at least 8",
    ),
    "theta_hat0 twice": (
        edited(set_at("team.theta_hat0", {"fraction": 1.0, "values": [1.0] * 8})),
        "team.theta_hat0",
        "both",
        "exactly one",
    ),
    "L not positive definite": (
        edited(set_at("gains.L", [[1.0, 2.0], [2.0, 1.0]])),
        "gains.L",
        "eigenvalue -1",
        "positive-definite",
    ),
    "explicit headings without values": (
        edited(set_at("team.headings", {"mode": "explicit"})),
        "team.headings.values",
        "missing",
        "explicit",
    ),
    "control period not a multiple": (
        edited(set_at("control_dt", 0.003)),
        "control_dt",
        "0.003",
        "multiple",
    ),
    "period with continuous ideal": (
        edited(lambda d: d.update(control_dt=0.002, plant={"kind": "ideal"})),
        "control_dt",
        "continuous",
        "sampled",
    ),
    "loss probability 1": (
        edited(set_at("sensing", {"loss_probability": 1.0})),
        "sensing.loss_probability",
        "found 1.0",
        "< 1",
    ),
    "projection lower > upper": (
        edited(set_at("adaptation.projection", {"lower": [1.0] * 8, "upper": [0.0] * 8})),
        "adaptation.projection.lower[0]",
        ">= upper",
        "lower < upper",
    ),
    "team not a mapping": (edited(set_at("team", 3)), "team", "found 3", "a mapping"),
}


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
    st.none(),
    st.booleans(),
    st.integers(-(10**12), 10**12),
    st.text(max_size=8),
    st.floats(allow_nan=True, allow_infinity=True),
    st.lists(st.floats(-50, 50), max_size=4),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
    st.sampled_from([[0.0, 0.0], [[1.0, 2.0]], 1e-300, -0.0, 1e300, "model", "drawn"]),
)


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
