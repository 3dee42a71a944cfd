"""team_control against an independent plain-loop implementation of equations.md."""

from __future__ import annotations

import numpy as np
import pytest
from control_reference_impl import reference_law
from control_snapshots import LAW_OUTPUTS, random_snapshot

from formation_ctrl.controllers.do2008 import team_control

FIELDS = (*LAW_OUTPUTS, "D_nu_alpha_phi")


def _reference(snap, neighbours=None):
    g = snap.gains
    n = snap.pose.shape[0]
    return reference_law(
        snap.pose,
        snap.vel,
        snap.theta_hat,
        snap.offsets,
        snap.ref,
        float(g.k0),
        np.broadcast_to(g.k, (n,)),
        np.broadcast_to(g.L, (n, 2, 2)),
        np.broadcast_to(g.Gamma, (n, 8, 8)),
        np.broadcast_to(g.a_ij, (n, n)),
        np.broadcast_to(g.b_ij, (n, n)),
        np.broadcast_to(snap.dims.r, (n,)),
        np.broadcast_to(snap.dims.b, (n,)),
        psi=g.psi,
        p=g.p,
        neighbours=neighbours,
    )


def _assert_match(out, ref, rtol=1e-8):
    for name in FIELDS:
        got, want = np.asarray(getattr(out, name)), ref[name]
        scale = max(1.0, float(np.abs(want).max()))
        np.testing.assert_allclose(got, want, rtol=rtol, atol=rtol * 1e-2 * scale, err_msg=name)


@pytest.mark.parametrize("seed", range(40))
def test_team_control_matches_plain_loops(seed):
    snap = random_snapshot(seed, psi="arctan" if seed % 3 else "tanh")
    out = team_control(*snap.args())
    assert out.neighbours.any(), "snapshot without neighbours tests too little"
    _assert_match(out, _reference(snap))


def test_band_pairs_and_heading_extremes_are_covered():
    """The snapshots do exercise beta'' / beta''' (pairs inside the band) and phi_ie ~ 0, large."""
    in_band, tiny, large = 0, 0, 0
    for seed in range(40):
        snap = random_snapshot(seed)
        out = team_control(*snap.args())
        in_band += int(out.neighbours.sum())
        tiny += int(np.sum(np.abs(out.phi_ie) < 1e-8))
        large += int(np.sum(np.abs(out.phi_ie) > 6.0))
    assert in_band > 100 and tiny >= 40 and large >= 20


def test_explicit_neighbour_matrix_matches_plain_loops():
    """A given "i hears j" matrix (a subset of the disc) is used as given."""
    snap = random_snapshot(123, n=6)
    rng = np.random.default_rng(5)
    nbr = rng.random((6, 6)) < 0.6
    nbr = nbr & nbr.T
    np.fill_diagonal(nbr, False)
    out = team_control(*snap.args(), neighbours=nbr)
    ref = _reference(snap, neighbours=nbr)
    _assert_match(out, ref)


def test_snapshot_near_the_barrier():
    """Pairs 5 mm outside a_ij, where beta'' and beta''' are large: still 1e-8."""
    snap = random_snapshot(7, n=5, margin=0.005)
    _assert_match(team_control(*snap.args()), _reference(snap), rtol=1e-8)
