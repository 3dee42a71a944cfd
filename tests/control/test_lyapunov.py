"""The Lyapunov function (44) over the pairs closer than b_ij only equals its all-pairs
form: the pair search (dense and KD-tree paths), the sum of beta_ij, the law on those
pairs in the padded layout, and the runner's Observer, on random teams up to 200 robots."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_ctrl.control import Gains, RobotDims
from formation_ctrl.control.bump import PolynomialBump
from formation_ctrl.control.compiled.scalar import beta_poly, beta_sum_poly, quadratic_sum
from formation_ctrl.control.lyapunov import Gamma_inverse, beta_sum, phi_II
from formation_ctrl.control.neighbours import padded_indices
from formation_ctrl.control.potential import beta_derivs
from formation_ctrl.controllers.do2008 import TeamLaw, team_control
from formation_ctrl.params import PAPER_ROBOT
from formation_ctrl.plants.base import TeamState
from formation_ctrl.reference import Sinusoid
from formation_ctrl.runner.controllers import TeamTick
from formation_ctrl.runner.observe import Observer
from formation_ctrl.sensing.pairs import close_pairs


def beta_all_pairs(q: np.ndarray, gains: Gains) -> np.ndarray:
    """Eq. (22) of [Do2008] for every ordered pair: ``beta_ij`` (N, N), diagonal 0."""
    n = q.shape[0]
    d = q[:, None, :] - q[None, :, :]
    s = 0.5 * (d[..., 0] ** 2 + d[..., 1] ** 2)
    off = ~np.eye(n, dtype=bool)
    A = np.where(off, 0.5 * np.broadcast_to(gains.a_ij, (n, n)) ** 2, 0.5)
    B = np.where(off, 0.5 * np.broadcast_to(gains.b_ij, (n, n)) ** 2, 1.0)
    beta, *_ = beta_derivs(np.where(off, s, B), A, B, gains.bump_fn)
    return np.where(off, beta, 0.0)


def closer_than_b(q: np.ndarray, b_ij: float | np.ndarray) -> np.ndarray:
    """(N, N) bool ``|q_ij| < b_ij``, ``i != j``, by a plain loop over every pair."""
    n = q.shape[0]
    b = np.broadcast_to(np.asarray(b_ij, dtype=float), (n, n))
    out = np.zeros((n, n), dtype=bool)
    for i in range(n):
        for j in range(n):
            d = np.hypot(q[i, 0] - q[j, 0], q[i, 1] - q[j, 1])
            out[i, j] = i != j and d < b[i, j]
    return out


A_IJ = 1.0  # m: every generated pair is farther apart than this (no collision: beta finite)


def _team(seed: int, n: int, spacing: float, per_pair_b: bool):
    """A jittered grid of ``n`` robots ``spacing`` apart, every pair farther than a_ij,
    and gains whose b_ij (scalar or a symmetric (n, n)) put some pairs inside the band."""
    rng = np.random.default_rng(seed)
    columns = int(np.ceil(np.sqrt(n)))
    grid = spacing * np.column_stack([np.arange(n) % columns, np.arange(n) // columns])
    jitter = (spacing - A_IJ - 0.05) / (2.0 * np.sqrt(2.0))
    q = grid + rng.uniform(-jitter, jitter, size=(n, 2))
    if per_pair_b:
        b = rng.uniform(A_IJ + 0.5, 2.5 * spacing, size=(n, n))
        b = np.triu(b, 1) + np.triu(b, 1).T + 2.0 * np.eye(n)
    else:
        b = float(rng.uniform(A_IJ + 0.5, 2.5 * spacing))
    gains = Gains(k0=0.1, k=2.0, L=4.0 * np.eye(2), Gamma=0.2 * np.eye(8), a_ij=A_IJ, b_ij=b)
    pose = np.column_stack([q, rng.uniform(-np.pi, np.pi, n)])
    vel = np.column_stack([rng.uniform(0.5, 3.0, n), rng.uniform(-1.0, 1.0, n)])
    theta_hat = PAPER_ROBOT.Theta * rng.uniform(0.3, 2.0, size=(n, 8))
    offsets = grid - grid.mean(axis=0)
    ref = Sinusoid().sample(float(rng.uniform(0.0, 30.0)))
    return q, gains, pose, vel, theta_hat, offsets, ref


def _phi_II_all_pairs(pose, theta_hat, offsets, ref, out, gains, Theta, M_bar) -> float:
    """Eq. (44) written out over every ordered pair, with ``out`` the dense-matrix law."""
    e = pose[:, :2] - (ref.q_od + offsets)
    varpi = np.column_stack([out.v_ie, out.w_ie])
    Theta_tilde = Theta - theta_hat
    Gamma_inv = np.linalg.inv(gains.Gamma)
    return float(
        0.5 * np.sum(e * e)
        + 0.5 * np.sum(beta_all_pairs(pose[:, :2], gains))
        + 0.5 * np.sum(out.phi_ie**2)
        + 0.5 * np.einsum("ni,ij,nj->", varpi, M_bar, varpi)
        + 0.5 * np.einsum("ni,ij,nj->", Theta_tilde, Gamma_inv, Theta_tilde)
    )


teams = st.tuples(
    st.integers(0, 2**31 - 1),
    st.integers(2, 200),
    st.floats(1.6, 6.0),
    st.booleans(),
)


@settings(max_examples=30, deadline=None)
@given(teams)
def test_support_is_the_laws_neighbour_relation(team) -> None:
    """The pair search at radius b_ij = the pairs i < j with |q_ij| < b_ij, on both the
    dense (N <= 48) and the grid/KD-tree path, and its rows = padded_indices of them."""
    seed, n, spacing, per_pair_b = team
    q, gains, *_ = _team(seed, n, spacing, per_pair_b)
    nbr = closer_than_b(q, gains.b_ij)
    pairs = close_pairs(q, gains.b_ij)
    i_ref, j_ref = np.nonzero(np.triu(nbr, k=1))
    np.testing.assert_array_equal(pairs.i, i_ref)
    np.testing.assert_array_equal(pairs.j, j_ref)
    idx, mask = pairs.rows()
    idx_ref, mask_ref = padded_indices(nbr)
    np.testing.assert_array_equal(mask, mask_ref)
    np.testing.assert_array_equal(idx[mask], idx_ref[mask_ref])


@settings(max_examples=30, deadline=None)
@given(teams)
def test_beta_sum_over_close_pairs_is_the_all_pairs_sum(team) -> None:
    """sum_{i<j} beta_ij over the close pairs = half the (N, N) sum, to 1e-12 relative."""
    seed, n, spacing, per_pair_b = team
    q, gains, *_ = _team(seed, n, spacing, per_pair_b)
    expected = 0.5 * float(np.sum(beta_all_pairs(q, gains)))
    assert np.isfinite(expected)
    assert beta_sum(q, gains) == pytest.approx(expected, rel=1e-12, abs=0.0)


@settings(max_examples=20, deadline=None)
@given(teams)
def test_phi_II_on_close_pairs_is_the_all_pairs_form(team) -> None:
    """(44) from the law on the close pairs (padded layout) and the close-pair beta sum
    equals (44) written over all pairs with the dense-matrix law, to 1e-12 relative."""
    seed, n, spacing, per_pair_b = team
    q, gains, pose, vel, theta_hat, offsets, ref = _team(seed, n, spacing, per_pair_b)
    dims = RobotDims(r=0.15, b=0.3)
    Theta, M_bar = PAPER_ROBOT.Theta, PAPER_ROBOT.M_bar
    dense = team_control(pose, vel, theta_hat, offsets, ref, gains, dims)
    expected = _phi_II_all_pairs(pose, theta_hat, offsets, ref, dense, gains, Theta, M_bar)
    found = close_pairs(q, gains.b_ij)
    pairs = found.i, found.j
    out = TeamLaw(gains, dims, n)(pose, vel, theta_hat, offsets, ref, padded=found.rows())
    value = phi_II(pose, vel, theta_hat, offsets, ref, out, gains, Theta, M_bar, pairs)
    assert np.isfinite(expected) and expected > 0.0
    assert value == pytest.approx(expected, rel=1e-12, abs=0.0)
    assert phi_II(pose, vel, theta_hat, offsets, ref, out, gains, Theta, M_bar) == value
    Gamma_inv = Gamma_inverse(gains, n)  # computed once by a caller: the same value, bit for bit
    np.testing.assert_allclose(
        Gamma_inv @ np.asarray(gains.Gamma), np.broadcast_to(np.eye(8), (n, 8, 8)), atol=1e-12
    )
    assert (
        phi_II(pose, vel, theta_hat, offsets, ref, out, gains, Theta, M_bar, pairs, Gamma_inv)
        == value
    )


@pytest.mark.parametrize("n", [10, 120])
def test_observer_lyapunov_is_the_all_pairs_form(n: int) -> None:
    """The runner's Observer (its TeamLaw, b_max and pair search) gives the all-pairs (44)."""
    _, gains, pose, vel, theta_hat, offsets, ref = _team(7, n, 2.5, per_pair_b=False)
    dims = RobotDims(r=0.15, b=0.3)
    observer = Observer((PAPER_ROBOT,) * n, offsets, np.full(n, 0.4), TeamLaw(gains, dims, n))
    state = TeamState(t=0.0, pose=pose, vel=vel, omega=np.zeros((n, 2)), body_vel=vel.copy())
    dense = team_control(pose, vel, theta_hat, offsets, ref, gains, dims)
    expected = _phi_II_all_pairs(
        pose, theta_hat, offsets, ref, dense, gains, PAPER_ROBOT.Theta, PAPER_ROBOT.M_bar
    )
    assert observer.phi_II(state, theta_hat, ref) == pytest.approx(expected, rel=1e-12, abs=0.0)
    tick = TeamTick(
        tau=np.zeros((n, 2)),
        tau_requested=np.zeros((n, 2)),
        saturated=np.zeros(n, bool),
        series={"theta_hat": theta_hat},
    )
    series = observer.series(state, tick, ref, 0, with_lyapunov=True)
    assert series.lyapunov == pytest.approx(expected, rel=1e-12, abs=0.0)


@pytest.mark.parametrize("n", [2, 60])
def test_a_pair_exactly_at_b_ij_is_outside(n: int) -> None:
    """|q_ij| = b_ij exactly contributes nothing (beta = 0, property 3) and is not a pair;
    one ulp closer it is, on the dense and the tree path alike."""
    b = 5.0
    q = np.column_stack([20.0 * np.arange(n), np.zeros(n)])  # all others far apart
    q[1] = [b, 0.0]
    assert close_pairs(q, b).i.size == 0
    q[1] = [np.nextafter(b, 0.0), 0.0]
    pairs = close_pairs(q, b)
    assert list(zip(pairs.i.tolist(), pairs.j.tolist(), strict=True)) == [(0, 1)]


@settings(max_examples=40, deadline=None)
@given(
    st.integers(1, 6),
    st.floats(0.1, 2.0),
    st.floats(0.2, 5.0),
    st.lists(st.floats(-0.2, 1.2), min_size=1, max_size=30),
)
def test_compiled_beta_is_the_numpy_beta(p: int, a: float, width: float, ts) -> None:
    """compiled.scalar.beta_poly = potential.beta_derivs' beta with the polynomial bump, to
    1e-13 relative inside (A, B) (pow vs repeated products) plus what the rounding of
    ``s - A`` allows (1 - h ~ (s - A)^(p+1): a relative error of (p + 1) eps A / (s - A)),
    and exactly at the ends: 0 for s >= B, +inf for s <= A. Within a thousand ulps of A
    neither form has a digit left (one ulp above A, one may round 1 - h to 0, i.e. +inf):
    there both are only asked to be beyond 1e12. beta_sum_poly is their sum over the given
    pairs."""
    bump = PolynomialBump(p)
    A, B = 0.5 * a**2, 0.5 * (a + width) ** 2
    s = A + np.asarray(ts) * (B - A)
    s = np.concatenate([s, [A, B, np.nextafter(A, B), np.nextafter(B, A)]])
    expected = beta_derivs(s, A, B, bump)[0]
    got = np.array([beta_poly(x, A, B, bump.p, bump.K, bump.binom) for x in s])
    np.testing.assert_array_equal(got[s <= A], np.inf)
    np.testing.assert_array_equal(got[s >= B], 0.0)
    inside = (s > A) & (s < B)
    with np.errstate(divide="ignore"):
        cond = (p + 1) * A * np.finfo(float).eps / (s - A)
    digits = inside & (cond < 1e-3)
    err = np.abs(got[digits] - expected[digits])
    assert np.all(err <= (1e-13 + 2.0 * cond[digits]) * np.abs(expected[digits])), (s, got)
    assert np.all(got[inside & ~digits] > 1e12) and np.all(expected[inside & ~digits] > 1e12)
    # their sum over pairs of robots |q_ij| = sqrt(2 s) apart on the x axis
    d = np.sqrt(2.0 * s[digits])
    q = np.zeros((2 * d.size, 2))
    q[1::2, 0] = d
    i, j = np.arange(0, 2 * d.size, 2), np.arange(1, 2 * d.size, 2)
    ai, bi = np.full(d.size, a), np.full(d.size, a + width)
    total = beta_sum_poly(q, i, j, ai, bi, bump.p, bump.K, bump.binom)
    s_q = 0.5 * ((q[i, 0] - q[j, 0]) ** 2)
    rel = 1e-12 + 4.0 * float(np.max(cond[digits], initial=0.0))  # s_q rounds s again
    assert total == pytest.approx(float(np.sum(beta_derivs(s_q, A, B, bump)[0])), rel=rel)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 50), st.sampled_from([2, 8]))
def test_compiled_quadratic_sum_is_einsum(seed: int, n: int, m: int) -> None:
    """compiled.scalar.quadratic_sum = einsum("ni,nij,nj->") to 1e-13 relative, on (N, m, m)
    matrices and on a shared one broadcast to (N, m, m) (a stride-0 view)."""
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, m))
    A = rng.normal(size=(n, m, m))
    M = A @ A.transpose(0, 2, 1) + np.eye(m)  # positive definite: no cancellation to 0
    assert quadratic_sum(x, M) == pytest.approx(
        float(np.einsum("ni,nij,nj->", x, M, x)), rel=1e-13, abs=0.0
    )
    shared = np.broadcast_to(M[0], (n, m, m))
    assert quadratic_sum(x, shared) == pytest.approx(
        float(np.einsum("ni,ij,nj->", x, M[0], x)), rel=1e-13, abs=0.0
    )
