"""The law of [Do2008] for a team at given states: :func:`team_control`, :class:`TeamLaw`.

What the continuous-time loop, the Lyapunov function (44) and the tests evaluate: the N
robots' exact states as exchange 1, neighbours ``|q_ij| < b_ij`` by default (property 3 of
eq. 21), run through :class:`.controller.Do2008Team` and the one exchange of a control
tick (:func:`formation_ctrl.controllers.exchange.exchange`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from formation_ctrl.control.gains import N_THETA, Gains, RobotDims
from formation_ctrl.control.neighbours import padded_indices
from formation_ctrl.controllers.base import RobotInfo, TeamNeighbours, TeamObservation
from formation_ctrl.controllers.do2008.controller import Do2008Team
from formation_ctrl.controllers.exchange import exchange
from formation_ctrl.errors import ConfigError
from formation_ctrl.reference import ReferenceSample
from formation_ctrl.sensing.pairs import close_pairs


@dataclass(frozen=True)
class TeamOutput:
    """The law's outputs for N robots, robot on axis 0 ([Do2008] eq. 15-46).

    ``tau`` (N, 2) wheel torques [N m] (right, left) and ``theta_hat_dot`` (N, 8) (eq. 46);
    ``Omega`` (N, 2) eq. (24) [m]; ``Psi`` (N, 2) psi(Omega); ``alpha_phi, alpha_v,
    alpha_w`` (N,) eq. (30), (38); ``alpha_v_dot, alpha_w_dot`` (N,) eq. (42); ``phi_ie``
    (N,) ``phi_i - alpha_phi_i`` (eq. 15, not wrapped); ``v_ie, w_ie`` (N,) eq. (15), (34);
    ``alpha_phi_dot`` (N,) the rate of alpha_phi along the actual motion and
    ``D_nu_alpha_phi`` (N,) its rate along nu, the last term of (38) [rad/s];
    ``sigma`` (N, 2) the bracket of (46); ``regressor`` (N, 2, 8) Phi_i (43);
    ``neighbours`` (N, N) bool, who heard whom, or None when the caller gave the
    neighbours in the padded layout (``padded=``), so that no N x N matrix is ever built.
    """

    tau: np.ndarray
    theta_hat_dot: np.ndarray
    Omega: np.ndarray
    Psi: np.ndarray
    alpha_phi: np.ndarray
    alpha_v: np.ndarray
    alpha_w: np.ndarray
    alpha_v_dot: np.ndarray
    alpha_w_dot: np.ndarray
    phi_ie: np.ndarray
    v_ie: np.ndarray
    w_ie: np.ndarray
    alpha_phi_dot: np.ndarray
    D_nu_alpha_phi: np.ndarray
    sigma: np.ndarray
    regressor: np.ndarray
    neighbours: np.ndarray | None


def _shaped(name: str, x: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.shape != shape:
        raise ConfigError(f"team_control: {name} must have shape {shape}, got {x.shape}")
    return x


def _padded(padded: tuple[np.ndarray, np.ndarray], n: int) -> tuple[np.ndarray, np.ndarray]:
    """Check the caller's padded neighbours: ``(idx, mask)`` (n, K) int / bool."""
    idx, mask = np.asarray(padded[0]), np.asarray(padded[1], dtype=bool)
    if idx.ndim != 2 or idx.shape[0] != n or mask.shape != idx.shape:
        raise ConfigError(
            f"team_control: padded (idx, mask) must both have shape ({n}, K), "
            f"got {idx.shape} and {mask.shape}"
        )
    if not np.issubdtype(idx.dtype, np.integer):
        raise ConfigError(f"team_control: padded idx must be integers, got {idx.dtype}")
    idx = np.where(mask, idx, 0)  # padding slots may hold anything: point them at robot 0
    if idx.size and (idx.min() < 0 or idx.max() >= n):
        raise ConfigError(f"team_control: padded idx must lie in [0, {n})")
    if np.any(mask & (idx == np.arange(n)[:, None])):
        raise ConfigError("team_control: padded neighbours list a robot as its own neighbour")
    return idx, mask


class TeamLaw:
    """The law for a team of ``n`` with fixed gains and dimensions, set up once (an
    integrator calls it many times). Calling it is :func:`team_control`.

    ``backend``: as the ``do2008`` param (:func:`.backend.resolve_backend`); the attribute
    ``backend`` says which one runs.
    """

    def __init__(self, gains: Gains, dims: RobotDims, n: int, backend: str | None = None) -> None:
        gains.check_team(n)
        self.gains, self.n = gains, n
        r, b = dims.team(n)
        robots = [
            RobotInfo(
                i, f"robot {i}", np.zeros(2), float(r[i]), float(b[i]), 0.0, np.inf, None, None
            )
            for i in range(n)
        ]
        params = {"gains": gains, "theta_hat0": np.zeros((n, N_THETA)), "backend": backend}
        self.team = Do2008Team(robots, params)
        self.backend = self.team.law.backend

    def __call__(
        self,
        pose: np.ndarray,
        vel: np.ndarray,
        theta_hat: np.ndarray,
        offsets: np.ndarray,
        ref: ReferenceSample,
        neighbours: np.ndarray | None = None,
        *,
        padded: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> TeamOutput:
        """See :func:`team_control`.

        ``padded = (idx, mask)``, each (N, K) (int, bool), gives the neighbours directly in
        the padded layout: slot ``(i, k)`` is robot ``idx[i, k]`` if ``mask[i, k]`` (never
        i itself), in any order of the real slots (the sums go slot by slot, so the order
        is the caller's). A caller with a KD-tree thus never builds an N x N matrix; the
        output's ``neighbours`` is then None. ``padded`` and ``neighbours`` exclude each
        other.
        """
        n = self.n
        pose = _shaped("pose", pose, (n, 3))
        vel = _shaped("vel", vel, (n, 2))
        theta_hat = _shaped("theta_hat", theta_hat, (n, N_THETA))
        offsets = _shaped("offsets", offsets, (n, 2))
        nbr: np.ndarray | None
        if padded is not None:
            if neighbours is not None:
                raise ConfigError("team_control: give neighbours or padded, not both")
            idx, mask = _padded(padded, n)
            nbr = None
        else:
            if neighbours is None:
                nbr = _closer_than_b(pose[:, :2], self.gains.b_ij)
            else:
                nbr = np.asarray(neighbours, dtype=bool)
                if nbr.shape != (n, n):
                    raise ConfigError(
                        f"team_control: neighbours must have shape ({n}, {n}), got {nbr.shape}"
                    )
                nbr = nbr & ~np.eye(n, dtype=bool)
            idx, mask = padded_indices(nbr)
        return _copied(self.evaluate(pose, vel, theta_hat, offsets, ref, idx, mask, nbr))

    def evaluate(
        self,
        pose: np.ndarray,
        vel: np.ndarray,
        theta_hat: np.ndarray,
        offsets: np.ndarray,
        ref: ReferenceSample,
        idx: np.ndarray,
        mask: np.ndarray,
        neighbours: np.ndarray | None = None,
    ) -> TeamOutput:
        """The law as :meth:`__call__` with ``padded=(idx, mask)``, for a caller that
        built its arguments itself (the observer's Lyapunov function, every recorded
        tick): nothing is checked (float arrays of the shapes of :meth:`__call__`, ``idx``
        within the team and never a robot's own index on a real slot) and nothing copied
        (the output's arrays are the law's, overwritten by its next call). ``neighbours``
        is passed through to the output."""
        heard = TeamNeighbours(
            index=np.where(mask, idx, -1), pose=pose[idx], vel=vel[idx], offset=offsets[idx]
        )
        law = self.team.law
        law.offsets, law.theta_hat = offsets, theta_hat
        exchange(self.team, TeamObservation(t=0.0, pose=pose, vel=vel, ref=ref, neighbours=heard))
        s1, s2 = law.s1, law.s2
        return TeamOutput(
            tau=s2.tau,
            theta_hat_dot=s2.theta_hat_dot,
            Omega=s1.Omega,
            Psi=s1.Psi,
            alpha_phi=s1.alpha_phi,
            alpha_v=s1.alpha_v,
            alpha_w=s2.alpha_w,
            alpha_v_dot=s1.alpha_v_dot,
            alpha_w_dot=s2.alpha_w_dot,
            phi_ie=s1.phi_ie,
            v_ie=s2.varpi_ie[:, 0],
            w_ie=s2.varpi_ie[:, 1],
            alpha_phi_dot=s1.alpha_phi_dot,
            D_nu_alpha_phi=s2.D_nu_alpha_phi,
            sigma=s2.sigma,
            regressor=s2.regressor,
            neighbours=neighbours,
        )


def _copied(out: TeamOutput) -> TeamOutput:
    """``out`` with every array its own (C-ordered copies)."""
    return TeamOutput(
        **{
            f.name: None if getattr(out, f.name) is None else np.array(getattr(out, f.name))
            for f in fields(out)
        }
    )


def team_control(
    pose: np.ndarray,
    vel: np.ndarray,
    theta_hat: np.ndarray,
    offsets: np.ndarray,
    ref: ReferenceSample,
    gains: Gains,
    dims: RobotDims,
    neighbours: np.ndarray | None = None,
    *,
    padded: tuple[np.ndarray, np.ndarray] | None = None,
    backend: str | None = None,
) -> TeamOutput:
    """Eq. (15)-(46) of [Do2008] for a team: torques and update laws of all N robots.

    ``pose`` (N, 3) [x, y, phi] (phi continuous, never wrapped); ``vel`` (N, 2) [v, w];
    ``theta_hat`` (N, 8) in the order of Theta (derivation.md §5); ``offsets`` (N, 2) l_i
    [m]; ``ref`` the common reference at this time; ``neighbours`` (N, N) bool "i hears j"
    (default: ``|q_ij| < b_ij``, i != j), or ``padded = (idx, mask)`` the same in the
    padded layout (see :meth:`TeamLaw.__call__`). Two exchanges per call are exact
    (derivation.md §6). ``backend`` as for :class:`TeamLaw`.

    The law is defined only where the paper defines it: with a pair at or inside
    ``a_ij`` (a collision, beta' = -inf) the outputs are not finite, and condition (26)
    (``e_par . u_i > 0``) is the scenario's to check. For repeated calls with the same
    gains (an integrator), build a :class:`TeamLaw` once and call it.
    """
    pose = np.asarray(pose, dtype=float)
    if pose.ndim != 2 or pose.shape[1] != 3:
        raise ConfigError(f"team_control: pose must have shape (N, 3), got {pose.shape}")
    law = TeamLaw(gains, dims, pose.shape[0], backend)
    return law(pose, vel, theta_hat, offsets, ref, neighbours, padded=padded)


def _closer_than_b(q: np.ndarray, b_ij: float | np.ndarray) -> np.ndarray:
    """The law's default neighbours (N, N) bool: ``|q_ij| < b_ij``, ``i != j`` (property 3
    of eq. (21): beyond ``b_ij`` a pair contributes exactly nothing), from the one pair
    search (:func:`~formation_ctrl.sensing.pairs.close_pairs`)."""
    pairs = close_pairs(q, b_ij)
    nbr = np.zeros((q.shape[0], q.shape[0]), dtype=bool)
    nbr[pairs.i, pairs.j] = True
    nbr[pairs.j, pairs.i] = True
    return nbr
