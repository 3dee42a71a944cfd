"""The team law on padded neighbours (TeamLaw(..., padded=)) and the compiled kernel."""

from __future__ import annotations

import numpy as np
import pytest
from control_snapshots import LAW_OUTPUTS, random_snapshot

from formation_ctrl.control import team_control
from formation_ctrl.control.neighbours import padded_indices
from formation_ctrl.control.team import TeamLaw
from formation_ctrl.errors import ConfigError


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
