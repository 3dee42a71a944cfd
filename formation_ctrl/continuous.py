"""Continuous-time closed loop of [Do2008] on the ideal plant (eq. 5) — the law's own setting.

The runner is the one place that knows both sides: the ideal plant's vector field
(:func:`formation_ctrl.plants.ideal.integrate_closed_loop`) and the controller
(:func:`formation_ctrl.control.team_control`), evaluated inside the adaptive integrator
with the estimates ``theta_hat`` (46) integrated alongside the state. Headings are
integrated continuously and never wrapped. After the run every sample is re-evaluated
for the diagnostics: torques, errors, the Lyapunov function (44) and the gaps.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from formation_ctrl.control import Gains, RobotDims, phi_II, phi_II_rate
from formation_ctrl.controllers.do2008 import TeamLaw, TeamOutput
from formation_ctrl.params import DiffDriveParams
from formation_ctrl.plants.ideal import ClosedLoopResult, integrate_closed_loop
from formation_ctrl.reference import Reference


@dataclass(frozen=True)
class ContinuousResult:
    """Samples of a continuous-time run, robot on axis 1 after the time axis (T samples).

    ``t`` (T,) [s]; ``pose`` (T, N, 3); ``vel`` (T, N, 2); ``theta_hat`` (T, N, 8);
    ``tau`` (T, N, 2) [N m]; ``position_error`` (T, N) ``|q_i - q_id|`` [m];
    ``heading_error`` (T, N) ``phi_i - phi_od`` wrapped to (-pi, pi] [rad]; ``phi_ie`` (T, N)
    eq. (15) (not wrapped); ``phi_II`` (T,) eq. (44) and ``phi_II_rate`` (T,) eq. (48)
    with the plant's true parameters; ``phi_II_rate_integral`` (T,) the integral of (48)
    from 0, integrated by the solver alongside the state (so ``phi_II - phi_II[0]`` must
    equal it to the integration error); ``min_distance`` (T,) the smallest ``|q_ij|`` [m];
    ``gap_all`` (T,) ``min_ij |q_ij| - a_ij`` [m] (Fig. 4e); ``status, message, nfev`` of the
    integrator (status < 0: stopped early, the samples end there); ``wall_time`` [s].
    """

    t: np.ndarray
    pose: np.ndarray
    vel: np.ndarray
    theta_hat: np.ndarray
    tau: np.ndarray
    position_error: np.ndarray
    heading_error: np.ndarray
    phi_ie: np.ndarray
    phi_II: np.ndarray
    phi_II_rate: np.ndarray
    phi_II_rate_integral: np.ndarray
    min_distance: np.ndarray
    gap_all: np.ndarray
    status: int
    message: str
    nfev: int
    wall_time: float


def pair_distances(q: np.ndarray) -> np.ndarray:
    """``|q_ij|`` (N, N) [m] with +inf on the diagonal."""
    d = np.linalg.norm(q[:, None, :] - q[None, :, :], axis=-1)
    np.fill_diagonal(d, np.inf)
    return d


def simulate_continuous(
    params: DiffDriveParams,
    pose0: np.ndarray,
    vel0: np.ndarray,
    theta_hat0: np.ndarray,
    offsets: np.ndarray,
    reference: Reference,
    gains: Gains,
    dims: RobotDims,
    t_end: float,
    t_eval: np.ndarray | None = None,
    adapt: bool = True,
    method: str = "DOP853",
    rtol: float = 1e-10,
    atol: float = 1e-10,
    backend: str | None = None,
) -> ContinuousResult:
    """Integrate eq. (5) of [Do2008] under the continuous-time law (15)-(46) from t = 0.

    ``pose0`` (N, 3), ``vel0`` (N, 2) [v, w], ``theta_hat0`` (N, 8), ``offsets`` (N, 2);
    ``params`` the true robot (the plant's; the controller sees only ``dims``, ``gains`` and
    its estimates). ``adapt=False`` freezes ``theta_hat`` at ``theta_hat0``. ``t_eval``:
    sample times (default: the integrator's own steps). ``backend``: the law's
    implementation (:class:`~formation_ctrl.controllers.do2008.TeamLaw`).
    """
    pose0 = np.asarray(pose0, dtype=float)
    n = pose0.shape[0]
    offsets = np.asarray(offsets, dtype=float)
    state0 = np.concatenate([pose0, np.asarray(vel0, dtype=float)], axis=1)
    theta0 = np.asarray(theta_hat0, dtype=float).reshape(n, 8)
    frozen = np.zeros(n * 8)
    law = TeamLaw(gains, dims, n, backend)
    aux_dot = np.empty(n * 8 + 1)

    def feedback(t: float, state: np.ndarray, aux: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The law, (46)'s update of theta_hat, and (48) integrated alongside (aux[-1])."""
        ref = reference.sample(t)
        out = law(state[:, :3], state[:, 3:5], aux[:-1].reshape(n, 8), offsets, ref)
        aux_dot[:-1] = out.theta_hat_dot.ravel() if adapt else frozen
        aux_dot[-1] = phi_II_rate(out, ref, gains, params.D_bar)
        return out.tau, aux_dot.copy()

    start = time.perf_counter()
    run: ClosedLoopResult = integrate_closed_loop(
        params,
        state0,
        feedback,
        (0.0, float(t_end)),
        aux0=np.concatenate([theta0.ravel(), [0.0]]),
        method=method,
        rtol=rtol,
        atol=atol,
        t_eval=t_eval,
    )
    wall = time.perf_counter() - start
    return _diagnose(run, params, offsets, reference, law, wall)


def _diagnose(
    run: ClosedLoopResult,
    params: DiffDriveParams,
    offsets: np.ndarray,
    reference: Reference,
    law: TeamLaw,
    wall: float,
) -> ContinuousResult:
    T, n = run.state.shape[0], run.state.shape[1]
    theta_hat = run.aux[:, :-1].reshape(T, n, 8)
    tau = np.empty((T, n, 2))
    pos_err, head_err, phi_ie = np.empty((T, n)), np.empty((T, n)), np.empty((T, n))
    lyap, rate, dmin, gap = np.empty(T), np.empty(T), np.empty(T), np.empty(T)
    gains = law.gains
    a = np.broadcast_to(gains.a_ij, (n, n))
    for k in range(T):
        pose, vel = run.state[k, :, :3], run.state[k, :, 3:5]
        ref = reference.sample(run.t[k])
        out: TeamOutput = law(pose, vel, theta_hat[k], offsets, ref)
        tau[k] = out.tau
        pos_err[k] = np.linalg.norm(pose[:, :2] - (ref.q_od + offsets), axis=1)
        head_err[k] = np.angle(np.exp(1j * (pose[:, 2] - ref.phi_od)))
        phi_ie[k] = out.phi_ie
        lyap[k] = phi_II(
            pose, vel, theta_hat[k], offsets, ref, out, gains, params.Theta, params.M_bar
        )
        rate[k] = phi_II_rate(out, ref, gains, params.D_bar)
        d = pair_distances(pose[:, :2])
        dmin[k] = d.min()
        gap[k] = np.min(d - np.where(np.isinf(d), 0.0, a))
    return ContinuousResult(
        t=run.t,
        pose=run.state[:, :, :3],
        vel=run.state[:, :, 3:5],
        theta_hat=theta_hat,
        tau=tau,
        position_error=pos_err,
        heading_error=head_err,
        phi_ie=phi_ie,
        phi_II=lyap,
        phi_II_rate=rate,
        phi_II_rate_integral=run.aux[:, -1],
        min_distance=dmin,
        gap_all=gap,
        status=run.status,
        message=run.message,
        nfev=run.nfev,
        wall_time=wall,
    )


def paper_setup(seed: int, params: DiffDriveParams | None = None) -> dict:
    """The Section V scenario of [Do2008] as keyword arguments of :func:`simulate_continuous`.

    N = 10 robots on the two rings of ``paper_rings()``, headings ``random_headings(10,
    seed)`` used as drawn, wheel speeds 0, ``theta_hat(0) = Theta / 2``, the sinusoid
    reference (``s_dot = 2``), offsets ``polygon_offsets(10, 10)``; p = 4,
    ``a_ij = 2 R_lo = 3.6`` m, ``b_ij = R_hi = 5`` m, psi = arctan, ``k0 = 0.1``,
    ``k_i = 2``, ``L_i = 4 I_2``, ``Gamma_i = 0.2 I_8``.
    """
    from formation_ctrl.formations import paper_rings, polygon_offsets, random_headings
    from formation_ctrl.params import PAPER_ROBOT
    from formation_ctrl.reference import Sinusoid

    params = PAPER_ROBOT if params is None else params
    n = 10
    return dict(
        params=params,
        pose0=np.column_stack([paper_rings(n), random_headings(n, seed)]),
        vel0=np.zeros((n, 2)),
        theta_hat0=np.tile(params.Theta / 2.0, (n, 1)),
        offsets=polygon_offsets(n, 10.0),
        reference=Sinusoid(amplitude=10.0, wavenumber=0.1, s_dot=2.0),
        gains=Gains(
            k0=0.1,
            k=2.0,
            L=4.0 * np.eye(2),
            Gamma=0.2 * np.eye(8),
            psi="arctan",
            bump="polynomial",
            p=4,
            a_ij=3.6,
            b_ij=5.0,
        ),
        dims=RobotDims(r=params.r, b=params.b),
    )
