"""Random snapshots of a team for the control-law tests (seeded, reproducible)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from formation_ctrl.control import Gains, RobotDims
from formation_ctrl.controllers.do2008 import team_control
from formation_ctrl.reference import ReferenceSample, Sinusoid


@dataclass
class Snapshot:
    pose: np.ndarray
    vel: np.ndarray
    theta_hat: np.ndarray
    offsets: np.ndarray
    ref: ReferenceSample
    gains: Gains
    dims: RobotDims
    reference: Sinusoid
    t: float

    def args(self):
        return (self.pose, self.vel, self.theta_hat, self.offsets, self.ref, self.gains, self.dims)


def random_spd(rng, n_robots: int, dim: int) -> np.ndarray:
    A = rng.normal(size=(n_robots, dim, dim))
    return A @ np.swapaxes(A, 1, 2) + 0.5 * np.eye(dim)


def positions_with_band_pairs(rng, n: int, a: np.ndarray, b: np.ndarray, margin: float):
    """n positions, every pair farther than a_ij + margin, many pairs inside (a_ij, b_ij)."""
    q = np.zeros((0, 2))
    while len(q) < n:
        if len(q) == 0:
            cand = rng.uniform(-2, 2, size=2)
        else:  # near an existing robot, so that the band is populated
            j = rng.integers(len(q))
            ang = rng.uniform(0, 2 * np.pi)
            i = len(q)
            dist = rng.uniform(a[i, j] + margin, b[i, j] - 0.01)
            cand = q[j] + dist * np.array([np.cos(ang), np.sin(ang)])
        i = len(q)
        if all(np.linalg.norm(cand - q[j]) > a[i, j] + margin for j in range(i)):
            q = np.vstack([q, cand])
    return q


def random_snapshot(
    seed: int,
    n: int | None = None,
    margin: float = 0.05,
    psi: str = "arctan",
    heading_offsets=(0.0, 1e-9, 1e-4, 0.3, -6.5),
) -> Snapshot:
    """A team state with neighbours inside the band and some phi_ie tiny, some large."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 8)) if n is None else n
    a = rng.uniform(1.0, 3.0, size=(n, n))
    a = np.triu(a, 1) + np.triu(a, 1).T + np.eye(n)
    b = a + rng.uniform(1.0, 3.0, size=(n, n))
    b = np.triu(b, 1) + np.triu(b, 1).T + 3 * np.eye(n)
    q = positions_with_band_pairs(rng, n, a, b, margin)
    reference = Sinusoid(
        amplitude=rng.uniform(2, 10),
        wavenumber=rng.uniform(0.05, 0.3),
        s_dot=rng.uniform(0.5, 3.0),
        s0=rng.uniform(-5, 5),
    )
    t = float(rng.uniform(0, 30))
    ref = reference.sample(t)
    rho_1 = np.pi / 2 if psi == "arctan" else 1.0
    _, u_max = reference.u_od_bounds(0.0, 60.0)
    gains = Gains(
        k0=float(rng.uniform(0.2, 0.9) / (2 * rho_1 * u_max)),
        k=rng.uniform(0.5, 4.0, size=n),
        L=random_spd(rng, n, 2),
        Gamma=random_spd(rng, n, 8) * 0.2,
        psi=psi,
        p=int(rng.integers(3, 6)),
        a_ij=a,
        b_ij=b,
    )
    dims = RobotDims(r=rng.uniform(0.1, 0.3, size=n), b=rng.uniform(0.3, 0.7, size=n))
    offsets = rng.normal(scale=3.0, size=(n, 2))
    vel = np.column_stack([rng.uniform(-3, 3, n), rng.uniform(-2, 2, n)])
    theta_hat = rng.normal(scale=5.0, size=(n, 8))
    pose = np.column_stack([q, rng.uniform(-8, 8, n)])
    # headings at chosen distances from alpha_phi (which depends on positions only)
    alpha_phi = team_control(pose, vel, theta_hat, offsets, ref, gains, dims).alpha_phi
    for i, off in enumerate(heading_offsets[:n]):
        pose[i, 2] = alpha_phi[i] + off
    return Snapshot(pose, vel, theta_hat, offsets, ref, gains, dims, reference, t)


LAW_OUTPUTS = (
    "tau",
    "theta_hat_dot",
    "Omega",
    "alpha_phi",
    "alpha_v",
    "alpha_w",
    "alpha_v_dot",
    "alpha_w_dot",
    "phi_ie",
    "sigma",
)
"""The outputs of the law that both of its faces (team, per robot) and the independent
implementation give; tests compare these."""
