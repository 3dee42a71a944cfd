"""The team law on padded neighbours (TeamLaw(..., padded=)) and the compiled stages."""

from __future__ import annotations

import dataclasses

import numba
import numpy as np
import pytest
import yaml
from conftest import ROOT
from control_snapshots import LAW_OUTPUTS, random_snapshot
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_ctrl.control.bump import PolynomialBump
from formation_ctrl.control.compiled import workspace
from formation_ctrl.control.compiled.records import PSI_ARCTAN, PSI_TANH
from formation_ctrl.control.compiled.scalar import (
    beta_derivs_poly,
    heading_trig_scalar,
    psi_derivs,
)
from formation_ctrl.control.compiled.stages import stage_one_rows, stage_two_rows
from formation_ctrl.control.neighbours import PaddedNeighbours, padded_indices
from formation_ctrl.control.potential import beta_derivs
from formation_ctrl.control.psi import make_psi
from formation_ctrl.control.stage_one import PairTerms, StageOne, stage_one
from formation_ctrl.control.stage_two import StageOneHeard, StageTwo, stage_two
from formation_ctrl.control.trig import heading_trig
from formation_ctrl.controllers.do2008 import TeamLaw, TeamOutput, team_control
from formation_ctrl.errors import ConfigError
from formation_ctrl.scenario import ScenarioError, load_scenario_text
from formation_ctrl.sensing.pairs import close_pairs


@pytest.mark.parametrize("seed", range(4))
def test_padded_neighbours_give_the_matrix_result(seed):
    snap = random_snapshot(seed)
    base = team_control(*snap.args())
    idx, mask = padded_indices(base.neighbours)
    # extra padding columns pointing anywhere (even at the robot itself) change nothing
    n = idx.shape[0]
    idx = np.concatenate([idx, np.tile(np.arange(n)[:, None], (1, 2))], axis=1)
    mask = np.concatenate([mask, np.zeros((n, 2), dtype=bool)], axis=1)
    out = team_control(*snap.args(), padded=(idx, mask))
    assert out.neighbours is None
    for name in (*LAW_OUTPUTS, "regressor", "Psi", "alpha_phi_dot", "D_nu_alpha_phi"):
        np.testing.assert_array_equal(getattr(out, name), getattr(base, name), err_msg=name)


@pytest.mark.parametrize("backend", ["compiled", "numpy"])
def test_evaluate_is_the_checked_call_without_copies(backend):
    """TeamLaw.evaluate (the observer's unchecked path) gives __call__'s numbers bit for
    bit, in the law's own arrays: the next evaluation overwrites them."""
    snap = random_snapshot(8, n=6)
    law = TeamLaw(snap.gains, snap.dims, 6, backend=backend)
    args = (snap.pose, snap.vel, snap.theta_hat, snap.offsets, snap.ref)
    idx, mask = close_pairs(snap.pose[:, :2], snap.gains.b_ij).rows()
    want = law(*args, padded=(idx, mask))
    got = law.evaluate(*args, idx, mask)
    for f in dataclasses.fields(TeamOutput):
        if f.name != "neighbours":
            np.testing.assert_array_equal(getattr(got, f.name), getattr(want, f.name), f.name)
    tau = got.tau.copy()
    moved = snap.pose + np.array([0.01, 0.0, 0.0])
    law.evaluate(moved, *args[1:], idx, mask)
    assert backend == "numpy" or not np.array_equal(got.tau, tau)


def test_padded_rejects_bad_layouts():
    snap = random_snapshot(0, n=4)
    law = TeamLaw(snap.gains, snap.dims, 4)
    args = (snap.pose, snap.vel, snap.theta_hat, snap.offsets, snap.ref)
    idx = np.array([[1], [0], [3], [2]])
    mask = np.ones((4, 1), dtype=bool)
    with pytest.raises(ConfigError, match="not both"):
        law(*args, np.zeros((4, 4), dtype=bool), padded=(idx, mask))
    with pytest.raises(ConfigError, match="shape"):
        law(*args, padded=(idx[:3], mask[:3]))
    with pytest.raises(ConfigError, match="own neighbour"):
        law(*args, padded=(np.arange(4)[:, None], mask))
    with pytest.raises(ConfigError, match=r"\[0, 4\)"):
        law(*args, padded=(idx + 4, mask))


# --- the compiled stages against the numpy stages -------------------------------------

RTOL = 1e-12


def _assert_same_law(want: TeamOutput, got: TeamOutput) -> None:
    """Every field of the two outputs: the same non-finite entries (NaN, and infinities with
    their signs), finite entries within RTOL relative to the field's scale in this team.

    The scale of a field is its largest finite magnitude (so entries that are 0, or nearly
    0 by a cancellation, are compared absolutely at that scale); for phi_ie = phi - alpha_phi
    it is also |alpha_phi|, whose last bits (atan2 of the C library vs numpy's) phi_ie
    inherits absolutely.
    """
    for f in dataclasses.fields(TeamOutput):
        x, y = getattr(want, f.name), getattr(got, f.name)
        if f.name == "neighbours":
            assert (x is None) == (y is None)
            if x is not None:
                np.testing.assert_array_equal(x, y)
            continue
        assert x.shape == y.shape, f.name
        np.testing.assert_array_equal(np.isnan(x), np.isnan(y), err_msg=f"{f.name}: NaN")
        inf = np.isinf(x)
        np.testing.assert_array_equal(inf, np.isinf(y), err_msg=f"{f.name}: inf")
        np.testing.assert_array_equal(x[inf], y[inf], err_msg=f"{f.name}: sign of inf")
        fin = np.isfinite(x)
        if not fin.any():
            continue
        scale = np.abs(x[fin]).max()
        if f.name == "phi_ie":
            scale = max(scale, np.abs(want.alpha_phi[np.isfinite(want.alpha_phi)]).max())
        np.testing.assert_allclose(y[fin], x[fin], rtol=RTOL, atol=RTOL * scale, err_msg=f.name)


def _both(snap, p: int | None = None, **kwargs) -> tuple[TeamOutput, TeamOutput]:
    gains = snap.gains if p is None else dataclasses.replace(snap.gains, p=p)
    args = (snap.pose, snap.vel, snap.theta_hat, snap.offsets, snap.ref, gains, snap.dims)
    return (
        team_control(*args, backend="numpy", **kwargs),
        team_control(*args, backend="compiled", **kwargs),
    )


@pytest.mark.parametrize("p", [3, 4, 6])
@pytest.mark.parametrize("psi", ["arctan", "tanh"])
@pytest.mark.parametrize("margin", [0.05, 1e-9], ids=["inside the band", "very close to a"])
@pytest.mark.parametrize("seed", range(3))
def test_compiled_equals_numpy_on_fixed_snapshots(seed, margin, psi, p):
    snap = random_snapshot(300 + seed, margin=margin, psi=psi)
    want, got = _both(snap, p)
    assert want.neighbours.any()
    assert np.all(np.isfinite(want.tau))
    _assert_same_law(want, got)


def test_compiled_equals_numpy_far_apart_and_hearing_everyone():
    snap = random_snapshot(11, n=6)
    far = dataclasses.replace(snap, pose=snap.pose * np.array([100.0, 100.0, 1.0]))
    want, got = _both(far)
    assert not want.neighbours.any()
    _assert_same_law(want, got)
    everyone = ~np.eye(6, dtype=bool)  # pairs beyond b_ij heard: they add exactly nothing
    want, got = _both(snap, neighbours=everyone)
    d = np.linalg.norm(snap.pose[:, None, :2] - snap.pose[None, :, :2], axis=-1)
    assert np.any(everyone & (d >= snap.gains.b_ij))  # some heard pairs really out of band
    _assert_same_law(want, got)
    base = _both(snap)[0]  # as heard by |q_ij| < b_ij
    _assert_same_law(
        dataclasses.replace(base, neighbours=None), dataclasses.replace(got, neighbours=None)
    )


def test_compiled_on_uneven_padding_equals_numpy_and_itself():
    """Uneven neighbour counts, extra padded slots (before the real ones) holding junk:
    compiled equals numpy, and equals itself bit for bit whatever the padding."""
    snap = random_snapshot(23, n=7)
    want = team_control(*snap.args(), backend="compiled")
    counts = want.neighbours.sum(axis=1)
    assert len(set(counts)) > 1
    idx, mask = padded_indices(want.neighbours)
    rng = np.random.default_rng(0)
    n = idx.shape[0]
    idx2 = np.concatenate([idx, rng.integers(0, n, (n, 3))], axis=1)
    mask2 = np.concatenate([mask, np.zeros((n, 3), dtype=bool)], axis=1)
    for i in range(n):  # put robot i's padding first: sums go over real slots only
        order = np.argsort(mask2[i], kind="stable")
        idx2[i], mask2[i] = idx2[i, order], mask2[i, order]
    got = team_control(*snap.args(), backend="compiled", padded=(idx2, mask2))
    ref = team_control(*snap.args(), backend="numpy", padded=(idx2, mask2))
    for f in dataclasses.fields(TeamOutput):
        if f.name != "neighbours":
            np.testing.assert_array_equal(getattr(got, f.name), getattr(want, f.name), f.name)
    _assert_same_law(ref, dataclasses.replace(got, neighbours=None))


@pytest.mark.parametrize("p", [3, 6])
@pytest.mark.parametrize("where", [0.5, 1.0], ids=["inside a", "at a"])
def test_collision_gives_the_same_infinities(where, p):
    """A pair at or inside a_ij (beta' = -inf, eq. 21): the same non-finite outputs."""
    snap = random_snapshot(41, n=4)
    pose = snap.pose.copy()
    a01 = snap.gains.a_ij[0, 1]
    pose[1, :2] = pose[0, :2] + where * a01 * np.array([0.6, 0.8])
    with np.errstate(all="ignore"):  # the numpy stages meet inf * 0 here
        want, got = _both(dataclasses.replace(snap, pose=pose), p)
    assert not np.all(np.isfinite(want.tau[0]))
    _assert_same_law(want, got)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 7),
    margin=st.sampled_from([1e-12, 1e-7, 1e-3, 0.05, 0.3]),
    psi=st.sampled_from(["arctan", "tanh"]),
    p=st.sampled_from([3, 4, 5, 6]),
    spread=st.sampled_from([1.0, 1.0, 3.0]),
)
def test_compiled_equals_numpy_property(seed, n, margin, psi, p, spread):
    snap = random_snapshot(seed, n=n, margin=margin, psi=psi)
    pose = snap.pose * np.array([spread, spread, 1.0])
    want, got = _both(dataclasses.replace(snap, pose=pose), p)
    _assert_same_law(want, got)


@pytest.mark.parametrize("p", [1, 2, 3, 4, 6])
def test_scalar_beta_equals_potential_on_a_grid_with_the_edges(p):
    """compiled.scalar.beta_derivs_poly vs potential.beta_derivs: (A, B) and beyond, the ends
    exactly (0 at and beyond B, the signed infinities at and below A)."""
    bump = PolynomialBump(p)
    A, B = 0.7, 2.3
    s = np.concatenate(
        [
            np.linspace(-1.0, 3.0, 801),
            [A, B, np.nextafter(A, B), np.nextafter(B, A)],
            A + np.geomspace(1e-12, 1e-3, 40),
            B - np.geomspace(1e-12, 1e-3, 40),
        ]
    )
    _, b1, b2, b3 = beta_derivs(s, A, B, bump)
    got = np.array([beta_derivs_poly(x, A, B, p, bump.K, bump.binom) for x in s])
    for k, want in enumerate((b1, b2, b3)):
        np.testing.assert_array_equal(np.isinf(got[:, k]), np.isinf(want))
        np.testing.assert_array_equal(got[np.isinf(want), k], want[np.isinf(want)])
        fin = np.isfinite(want)
        np.testing.assert_allclose(got[fin, k], want[fin], rtol=1e-13, atol=0.0)
    assert np.all(got[s >= B] == 0.0)
    assert np.all(got[s <= A] == [-np.inf, np.inf, -np.inf])
    assert not np.isnan(got).any()


def test_scalar_psi_and_trig_equal_numpy():
    x = np.concatenate([np.linspace(-30, 30, 1201), [0.0, 0.5, -0.5, 0.4999999, 800.0]])
    for name in ("arctan", "tanh"):
        psi = make_psi(name)
        kind = PSI_ARCTAN if name == "arctan" else PSI_TANH
        got = np.array([psi_derivs(kind, v) for v in x])
        for k, want in enumerate((psi.value(x), psi.d1(x), psi.d2(x))):
            np.testing.assert_allclose(got[:, k], want, rtol=1e-14, atol=1e-300, err_msg=name)
    got = np.array([heading_trig_scalar(v) for v in x])
    for k, want in enumerate(heading_trig(x)):
        np.testing.assert_allclose(got[:, k], want, rtol=1e-13, atol=1e-16)


def _exchange_one(snap) -> tuple[PaddedNeighbours, np.ndarray]:
    """Exchange 1 of ``snap``'s team in the padded layout (|q_ij| < b_ij) and its indices."""
    n, g = snap.pose.shape[0], snap.gains
    idx, mask = close_pairs(snap.pose[:, :2], g.b_ij).rows()
    a, b = g.pair_ab(np.arange(n)[:, None], idx)
    nb = PaddedNeighbours(
        mask=mask,
        q=snap.pose[idx, :2],
        phi=snap.pose[idx, 2],
        v=snap.vel[idx, 0],
        w=snap.vel[idx, 1],
        a=a,
        b=b,
    )
    return nb, idx


def test_a_workspace_reused_with_other_constants_equals_fresh_evaluations():
    """One workspace called with other bumps, psi and k0 in turn (its compiled function
    resolved once per set of constants): each Stage I is that of a fresh workspace."""
    snap = random_snapshot(70, n=5)
    nb, _ = _exchange_one(snap)
    g = snap.gains
    ws = workspace.Workspace(*nb.mask.shape)
    args = (snap.pose, snap.vel, snap.offsets, nb, snap.ref)
    for p, psi, k0 in [(3, "arctan", g.k0), (6, "tanh", g.k0), (3, "arctan", 0.5 * g.k0)]:
        bump, psi_fn = PolynomialBump(p), make_psi(psi)
        want = workspace.stage_one(*args, k0, psi_fn, bump)
        got = ws.stage_one(*args, k0, psi_fn, bump)
        for name, x, y in zip(StageOne._fields[1:], want[1:], got[1:], strict=True):
            np.testing.assert_array_equal(y, x, err_msg=f"p={p} {psi} {name}")
        assert not np.array_equal(got.u, workspace.stage_one(*args, 2 * k0, psi_fn, bump).u)


@numba.njit
def _both_stages(one_constants, two_constants, tick, heard, theta_hat, one, two):
    """The compiled entries as a compiled caller calls them (records in, records out)."""
    stage_one_rows(one_constants, tick, one)
    stage_two_rows(two_constants, tick, heard, theta_hat, one, two)


@pytest.mark.parametrize("seed", range(2))
def test_compiled_entries_called_from_compiled_code_on_the_records(seed):
    """stage_one_rows / stage_two_rows called from a numba function on a workspace's input
    records, into fresh output records: the workspace's own outputs, bit for bit; and
    the outputs of the numpy stages to RTOL."""
    snap = random_snapshot(60 + seed, n=5)
    n, g = 5, snap.gains
    nb, idx = _exchange_one(snap)
    mask = nb.mask
    r, half_axle = snap.dims.team(n)
    ws = workspace.Workspace(*mask.shape)
    s1 = ws.stage_one(snap.pose, snap.vel, snap.offsets, nb, snap.ref, g.k0, g.psi_fn, g.bump_fn)
    heard = StageOneHeard(
        alpha_v=np.where(mask, s1.alpha_v[idx], 0.0),
        alpha_v_dot=np.where(mask, s1.alpha_v_dot[idx], 0.0),
        c=np.where(mask[..., None], s1.c[idx], 0.0),
    )
    gains = (
        np.array(np.broadcast_to(g.robot_k(np.arange(n)), (n,)), dtype=float),
        np.array([g.robot_L(i) for i in range(n)]),
        np.array([g.robot_Gamma(i) for i in range(n)]),
        r,
        half_axle,
    )
    s2 = ws.stage_two(s1, snap.vel, nb, heard, snap.theta_hat, snap.ref, g.k0, *gains)
    one, two = workspace.empty_stage_one(*mask.shape), workspace.empty_stage_two(n, 8)
    _both_stages(ws.one_constants, ws.two_constants, ws.tick, ws.heard, ws.theta_hat, one, two)
    pairs = [
        *zip(StageOne._fields, s1, one, strict=True),
        *zip(StageTwo._fields, s2, two, strict=True),
    ]
    for name, x, y in pairs:
        if name == "pairs":
            for part, xp, yp in zip(PairTerms._fields, x, y, strict=True):
                np.testing.assert_array_equal(yp, xp, err_msg=part)
        else:
            np.testing.assert_array_equal(y, x, err_msg=name)
    want_one = stage_one(snap.pose, snap.vel, snap.offsets, nb, snap.ref, g.k0, g.psi_fn, g.bump_fn)
    want_two = stage_two(want_one, snap.vel, nb, heard, snap.theta_hat, snap.ref, g.k0, *gains)
    for name, x, y in zip(StageTwo._fields, want_two, two, strict=True):
        np.testing.assert_allclose(y, x, rtol=RTOL, atol=RTOL * np.abs(x).max(), err_msg=name)


# --- choosing the backend ----------------------------------------------------------------


def test_backend_choice_is_visible_and_the_smooth_bump_stays_on_numpy():
    snap = random_snapshot(5, n=3)
    assert TeamLaw(snap.gains, snap.dims, 3).backend == "compiled"
    assert TeamLaw(snap.gains, snap.dims, 3, backend="numpy").backend == "numpy"
    smooth = dataclasses.replace(snap.gains, bump="smooth", p=None)
    assert TeamLaw(smooth, snap.dims, 3).backend == "numpy"
    with pytest.raises(ConfigError, match="valid backends: compiled, numpy"):
        TeamLaw(smooth, snap.dims, 3, backend="compiled")
    with pytest.raises(ConfigError, match="valid backends: compiled, numpy"):
        TeamLaw(snap.gains, snap.dims, 3, backend="numba")
    with pytest.raises(ConfigError, match="polynomial"):
        workspace.stage_one(
            snap.pose,
            snap.vel,
            snap.offsets,
            PaddedNeighbours(
                mask=np.zeros((3, 0), bool),
                q=np.zeros((3, 0, 2)),
                phi=np.zeros((3, 0)),
                v=np.zeros((3, 0)),
                w=np.zeros((3, 0)),
                a=np.zeros((3, 0)),
                b=np.zeros((3, 0)),
            ),
            snap.ref,
            0.1,
            smooth.psi_fn,
            smooth.bump_fn,
        )


PAPER = ROOT / "scenarios" / "paper_fig4.yaml"


def _resolved(edit=None):
    data = yaml.safe_load(PAPER.read_text())
    if edit:
        edit(data)
    text = yaml.safe_dump(data, sort_keys=False)
    return load_scenario_text(text, "scenarios/k.yaml", PAPER.parent).resolve()


def _backend(sc) -> str:
    return TeamLaw(sc.gains, sc.dims, sc.n, sc.controller.params.get("backend")).backend


def _with_backend(name):
    return lambda d: d.update(controller={"kind": "do2008", "params": {"backend": name}})


def test_scenario_backend_param():
    assert _backend(_resolved()) == "compiled"
    assert _backend(_resolved(_with_backend("numpy"))) == "numpy"
    assert _backend(_resolved(lambda d: d["gains"].update(bump="smooth", p=None))) == "numpy"
    with pytest.raises(
        ScenarioError, match=r"k\.yaml: controller\.params\.backend: found compiled .*smooth"
    ):
        _resolved(
            lambda d: (_with_backend("compiled")(d), d["gains"].update(bump="smooth", p=None))
        )
    with pytest.raises(ScenarioError, match=r"controller\.params\.backend: found 'fortran'"):
        _resolved(_with_backend("fortran"))
    with pytest.raises(ScenarioError, match="kernel: unknown key 'kernel'"):  # the old key
        _resolved(lambda d: d.update({"kernel": "numpy"}))
