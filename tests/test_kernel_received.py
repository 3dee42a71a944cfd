"""The runner's compiled entry on the channel's arrays (kernel_team.received_law) equals the
same law on a built Neighbours (control_snapshots.heard_law) bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from control_snapshots import heard_law, random_snapshot

from formation_ctrl.control import team_control
from formation_ctrl.control.kernel_team import TeamConstants, received_law
from formation_ctrl.control.neighbours import Neighbours, padded_indices
from formation_ctrl.control.team import TeamLaw

OUTPUTS = ("tau", "theta_hat_dot", "alpha_phi", "alpha_v", "alpha_w", "phi_e")


def _received(snap, seed):
    """Exchange 1 as the channel delivers it: index padded with -1 (plus one all-padding
    column), noisy heard states, zeros on padding."""
    team = team_control(*snap.args(), kernel="numpy")
    idx, mask = padded_indices(team.neighbours)
    n = idx.shape[0]
    idx = np.concatenate([idx, np.zeros((n, 1), dtype=idx.dtype)], axis=1)
    mask = np.concatenate([mask, np.zeros((n, 1), dtype=bool)], axis=1)
    index = np.where(mask, idx, -1)
    rng = np.random.default_rng(seed)
    sender = np.where(mask, idx, 0)
    pose = np.where(
        mask[..., None], snap.pose[sender] + rng.normal(scale=1e-3, size=(n, idx.shape[1], 3)), 0.0
    )
    vel = np.where(
        mask[..., None], snap.vel[sender] + rng.normal(scale=1e-2, size=(n, idx.shape[1], 2)), 0.0
    )
    return index, mask, pose, vel


@pytest.mark.parametrize("shared", [False, True])
@pytest.mark.parametrize("seed", range(3))
def test_received_law_equals_heard_law_bit_for_bit(seed, shared):
    snap = random_snapshot(70 + seed)
    g = snap.gains
    n = snap.pose.shape[0]
    if shared:  # one a_ij, b_ij for every pair (the (1, 1) constants): a band holding all
        off = ~np.eye(n, dtype=bool)
        g = dataclasses.replace(g, a_ij=float(g.a_ij[off].min()), b_ij=float(g.b_ij[off].max()))
    index, mask, pose, vel = _received(snap, seed)
    sender = np.where(mask, index, 0)
    a, b = g.pair_ab(np.arange(n)[:, None], sender)
    nb = Neighbours(mask=mask, q=pose[..., :2], phi=pose[..., 2], v=vel[..., 0], w=vel[..., 1],
                    a=a, b=b)  # fmt: skip
    law = TeamLaw(g, snap.dims, n)
    consts = TeamConstants.of(g, law.k, law.L, law.Gamma, law.r, law.b)
    assert consts.a_ij.shape == ((1, 1) if shared else (n, n))
    want = heard_law(consts, snap.pose, snap.vel, snap.theta_hat, snap.offsets, nb, sender,
                     snap.ref)  # fmt: skip
    got = received_law(consts, snap.pose, snap.vel, snap.theta_hat, snap.offsets, index, pose,
                       vel, snap.ref)  # fmt: skip
    assert set(got) == set(OUTPUTS)
    assert np.all(np.isfinite(want["tau"])) and np.abs(want["tau"]).max() > 0.0
    for name in OUTPUTS:
        np.testing.assert_array_equal(got[name], want[name], err_msg=name)
