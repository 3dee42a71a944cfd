"""The ideal plant: the robot dynamics (5)-(6) of [Do2008] with the true parameters.

State of one robot ``[x, y, phi, v, w]`` (pose of P0, heading, forward speed of P0, yaw
rate); a team is an (N, 5) array, robot on axis 0. Two ways to drive it:

- :class:`IdealPlant` implements the :class:`~formation_ctrl.plants.base.Plant` protocol:
  torques held constant over a control period (zero-order hold), fixed-step RK4 inside it;
- :func:`integrate_closed_loop` integrates ``f(state, feedback(t, state, aux))`` with an
  adaptive solver (continuous-time control), the feedback's own states (e.g. the adaptive
  estimates ``theta_hat``) integrated alongside in ``aux``.

The plant knows nothing about the controller: ``feedback`` is any callable.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.integrate import solve_ivp

from formation_ctrl.errors import ConfigError
from formation_ctrl.params import DiffDriveParams
from formation_ctrl.plants.base import Plant, StepReport, TeamState, scenario_world
from formation_ctrl.world import StaticWorld
from formation_ctrl.world.footprint import footprint_contacts

if TYPE_CHECKING:
    from formation_ctrl.scenario.resolve import ResolvedScenario

STATE_DIM = 5
"""Per-robot state ``[x, y, phi, v, w]``."""


@dataclass(frozen=True)
class TeamDynamics:
    """The coefficients of eq. (5)-(6) for every robot, each an (N,) array.

    ``r, b``: wheel radius and half axle [m]; ``c``: eq. (3); ``m11bar, m22bar``: the
    diagonal of ``Mbar`` (eq. 6); ``D_bar``: (N, 2, 2) damping ``Dbar`` (eq. 6).
    """

    r: np.ndarray
    b: np.ndarray
    c: np.ndarray
    m11bar: np.ndarray
    m22bar: np.ndarray
    D_bar: np.ndarray

    @property
    def n(self) -> int:
        return self.r.shape[0]

    @classmethod
    def from_params(
        cls, params: DiffDriveParams | Sequence[DiffDriveParams], n: int
    ) -> TeamDynamics:
        """Coefficients of eq. (3)/(6) for a team of ``n`` robots, identical or one each."""
        plist = [params] * n if isinstance(params, DiffDriveParams) else list(params)
        if len(plist) != n:
            raise ConfigError(f"got parameters for {len(plist)} robots, expected {n}")
        return cls(
            r=np.array([p.r for p in plist]),
            b=np.array([p.b for p in plist]),
            c=np.array([p.c for p in plist]),
            m11bar=np.array([p.M_bar[0, 0] for p in plist]),
            m22bar=np.array([p.M_bar[1, 1] for p in plist]),
            D_bar=np.array([p.D_bar for p in plist]),
        )


ParamsLike = DiffDriveParams | Sequence[DiffDriveParams] | TeamDynamics


def team_dynamics(params: ParamsLike, n: int) -> TeamDynamics:
    """``params`` as per-robot arrays for ``n`` robots."""
    if isinstance(params, TeamDynamics):
        if params.n != n:
            raise ConfigError(f"got dynamics for {params.n} robots, expected {n}")
        return params
    return TeamDynamics.from_params(params, n)


def omega_from_varpi(vel: np.ndarray, r: np.ndarray | float, b: np.ndarray | float) -> np.ndarray:
    """Eq. (4) of [Do2008]: omega = B varpi, omega_1 = (v + b w)/r (right), omega_2 = (v - b w)/r.

    ``vel`` (N, 2) = [v, w] [m/s, rad/s] -> (N, 2) wheel speeds [rad/s].
    """
    v, w = vel[..., 0], vel[..., 1]
    return np.stack([(v + b * w) / r, (v - b * w) / r], axis=-1)


def varpi_from_omega(omega: np.ndarray, r: np.ndarray | float, b: np.ndarray | float) -> np.ndarray:
    """Eq. (4) of [Do2008]: varpi = B^-1 omega.

    v = r (omega_1 + omega_2) / 2, w = r (omega_1 - omega_2) / (2 b); ``omega`` (N, 2) -> (N, 2).
    """
    o1, o2 = omega[..., 0], omega[..., 1]
    return np.stack([0.5 * r * (o1 + o2), 0.5 * r * (o1 - o2) / b], axis=-1)


def vector_field(state: np.ndarray, tau: np.ndarray, params: ParamsLike) -> np.ndarray:
    """Eq. (5)-(6) of [Do2008]: the time derivative of the team state.

    ``x_dot = v cos phi, y_dot = v sin phi, phi_dot = w,
    Mbar varpi_dot = -Cbar(w) varpi - Dbar varpi + Bbar tau`` with
    ``Cbar(w) = [[0, -b c w], [c w / b, 0]]`` and ``Bbar = B^-1``.
    ``state`` (N, 5), ``tau`` (N, 2) [N m] -> (N, 5).
    """
    dyn = team_dynamics(params, state.shape[0])
    phi, v, w = state[:, 2], state[:, 3], state[:, 4]
    D = dyn.D_bar
    half_r_tau = 0.5 * dyn.r * tau.T  # Bbar tau = [r (t1 + t2)/2, r (t1 - t2)/(2b)]
    out = np.empty_like(state)
    out[:, 0] = v * np.cos(phi)
    out[:, 1] = v * np.sin(phi)
    out[:, 2] = w
    out[:, 3] = (
        dyn.b * dyn.c * w * w - D[:, 0, 0] * v - D[:, 0, 1] * w + half_r_tau[0] + half_r_tau[1]
    ) / dyn.m11bar
    out[:, 4] = (
        -(dyn.c / dyn.b) * w * v
        - D[:, 1, 0] * v
        - D[:, 1, 1] * w
        + (half_r_tau[0] - half_r_tau[1]) / dyn.b
    ) / dyn.m22bar
    return out


def rk4_step(state: np.ndarray, tau: np.ndarray, dyn: TeamDynamics, h: float) -> np.ndarray:
    """One classical Runge-Kutta step of eq. (5) with ``tau`` held constant over ``h``."""
    k1 = vector_field(state, tau, dyn)
    k2 = vector_field(state + 0.5 * h * k1, tau, dyn)
    k3 = vector_field(state + 0.5 * h * k2, tau, dyn)
    k4 = vector_field(state + h * k3, tau, dyn)
    return state + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def initial_state(
    params: ParamsLike,
    pose0: np.ndarray,
    vel0: np.ndarray | None = None,
    omega0: np.ndarray | None = None,
) -> np.ndarray:
    """The (N, 5) state from poses (N, 3) and either [v, w] (N, 2) or wheel speeds (N, 2)."""
    pose0 = team_pose0(pose0)
    n = pose0.shape[0]
    dyn = team_dynamics(params, n)
    return np.concatenate([pose0, initial_varpi(omega0, vel0, n, dyn.r, dyn.b)], axis=1)


def team_pose0(pose0: np.ndarray) -> np.ndarray:
    """``pose0`` as an (N, 3) float array [x, y, phi]; ConfigError for another shape."""
    pose0 = np.asarray(pose0, dtype=float)
    if pose0.ndim != 2 or pose0.shape[1] != 3:
        raise ConfigError(f"pose0 must be (N, 3) [x, y, phi], got shape {pose0.shape}")
    return pose0


def initial_varpi(omega0: np.ndarray | None, vel0: np.ndarray | None, n: int, r, b) -> np.ndarray:
    """The initial [v, w] (N, 2) of a team: from wheel speeds ``omega0`` by eq. (4) (wheel
    radius ``r``, half axle ``b``), or ``vel0`` itself (a copy), or zeros; ConfigError if
    both are given."""
    if omega0 is not None and vel0 is not None:
        raise ConfigError("give either omega0 (wheel speeds) or vel0 ([v, w]), not both")
    if omega0 is not None:
        return varpi_from_omega(team_pairs(omega0, n, "omega0"), r, b)
    if vel0 is not None:
        return team_pairs(vel0, n, "vel0").copy()
    return np.zeros((n, 2))


def team_pairs(a: np.ndarray, n: int, name: str) -> np.ndarray:
    """``a`` as a float (n, 2) array (one pair per robot: wheel torques or speeds,
    ``[v, w]``); ConfigError naming ``name`` for another shape."""
    a = np.asarray(a, dtype=float)
    if a.shape != (n, 2):
        raise ConfigError(f"{name} must have shape ({n}, 2), got {a.shape}")
    return a


def team_params(sc: ResolvedScenario) -> DiffDriveParams:
    """The one robot model of the team of ``sc`` (eq. 5 here takes one parameter set);
    ConfigError if the team mixes models."""
    if len(set(sc.params)) == 1:
        return sc.params[0]
    raise ConfigError(f"{sc.source}: team.model: the ideal plant needs one model for the team")


class IdealPlant(Plant):
    """Eq. (5) of [Do2008] as a :class:`~formation_ctrl.plants.base.Plant`.

    ``advance(dt)`` integrates with fixed-step RK4 in equal substeps of at most ``substep``
    seconds, the torques of the last :meth:`apply` held constant (zero-order hold).

    ``world`` (a :class:`~formation_ctrl.world.StaticWorld`) and ``footprint`` ((k, 3) [x,
    y, radius] discs of the hull in the chassis frame,
    :func:`~formation_ctrl.world.footprint.hull_discs`): eq. (5) has no bodies, so a
    robot-obstacle contact is detected geometrically at the end of each period — a
    footprint disc touching an obstacle — and reported as MuJoCo's are; the motion is not
    changed by it.
    """

    def __init__(
        self,
        params: ParamsLike,
        pose0: np.ndarray,
        vel0: np.ndarray | None = None,
        omega0: np.ndarray | None = None,
        t0: float = 0.0,
        substep: float = 1e-3,
        world: StaticWorld | None = None,
        footprint: np.ndarray | None = None,
    ) -> None:
        if not substep > 0.0:
            raise ConfigError(f"substep must be positive, got {substep}")
        if (world is None) != (footprint is None):
            raise ConfigError("IdealPlant: give both world and footprint, or neither")
        self.world, self.footprint = world, footprint
        self._state = initial_state(params, pose0, vel0, omega0)
        self.dynamics = team_dynamics(params, self._state.shape[0])
        self._tau = np.zeros((self.n, 2))
        self._t = float(t0)
        self.substep = float(substep)

    @classmethod
    def from_scenario(cls, sc: ResolvedScenario, pose0: np.ndarray) -> IdealPlant:
        """Eq. (5) with the team's one model (:func:`team_params`), RK4 substeps of
        ``plant.ideal.substep``, obstacle contacts from the hull's footprint."""
        world = scenario_world(sc)
        return cls(
            team_params(sc),
            pose0,
            omega0=sc.omega0,
            substep=sc.plant_settings.substep,
            world=world,
            footprint=None if world is None else sc.hull,
        )

    @property
    def n(self) -> int:
        return self._state.shape[0]

    @property
    def t(self) -> float:
        return self._t

    @property
    def state(self) -> np.ndarray:
        """A copy of the (N, 5) state [x, y, phi, v, w]."""
        return self._state.copy()

    def read(self) -> TeamState:
        """Pose, [v, w], wheel speeds by eq. (4), body velocity [v, 0, w] (no slip)."""
        s = self._state
        vel = s[:, 3:5].copy()
        body_vel = np.stack([s[:, 3], np.zeros(self.n), s[:, 4]], axis=1)
        return TeamState(
            t=self._t,
            pose=s[:, 0:3].copy(),
            vel=vel,
            omega=omega_from_varpi(vel, self.dynamics.r, self.dynamics.b),
            body_vel=body_vel,
        )

    def apply(self, tau: np.ndarray) -> None:
        """Hold the wheel torques (N, 2) [N m] until the next call."""
        self._tau = team_pairs(tau, self.n, "tau").copy()

    def advance(self, dt: float) -> StepReport:
        """Integrate eq. (5) over ``dt`` seconds with the held torques (RK4 substeps)."""
        if not dt > 0.0:
            raise ConfigError(f"dt must be positive, got {dt}")
        n_sub = max(1, int(np.ceil(dt / self.substep - 1e-9)))
        h = dt / n_sub
        s = self._state
        for _ in range(n_sub):
            s = rk4_step(s, self._tau, self.dynamics, h)
        self._state = s
        self._t += dt
        if self.world is None:
            return StepReport()
        return StepReport(
            obstacle_contacts=footprint_contacts(s[:, 0:3], self.footprint, self.world)
        )


Feedback = Callable[[float, np.ndarray, np.ndarray | None], tuple[np.ndarray, np.ndarray | None]]
"""``feedback(t, state (N, 5), aux) -> (tau (N, 2), aux_dot)``."""

STATUS_NONFINITE = -2
""":attr:`ClosedLoopResult.status` when the feedback stopped the run by non-finite values."""


@dataclass(frozen=True)
class ClosedLoopResult:
    """Samples of a closed-loop run: ``t`` (T,), ``state`` (T, N, 5), ``aux`` (T, n_aux).

    ``status``: 0 reached the end, 1 a terminal event fired, -1 the solver failed,
    :data:`STATUS_NONFINITE` the feedback produced non-finite torques or rates (the samples
    end at the last accepted step). ``t_nonfinite``: the first time feedback was non-finite
    (also set when the solver recovered by shrinking its step), else ``None``.
    """

    t: np.ndarray
    state: np.ndarray
    aux: np.ndarray | None
    status: int
    message: str
    nfev: int
    t_events: list[np.ndarray] | None
    t_nonfinite: float | None
    dense: Callable[[np.ndarray], np.ndarray] | None = None
    """With ``dense_output``: the solver's continuous extension, times (M,) -> flat
    ``[state.ravel(), aux]`` (M, n_y), accurate to the integration tolerances."""

    @property
    def success(self) -> bool:
        return self.status >= 0


def nonfinite_message(t_bad: float, t_stop: float) -> str:
    """Why a closed-loop integration stopped when its feedback turned non-finite."""
    return f"feedback gave non-finite values from t = {t_bad:.9g} s; stopped at t = {t_stop:.9g} s"


def integrate_closed_loop(
    plant_or_params: IdealPlant | ParamsLike,
    state0: np.ndarray,
    feedback: Feedback,
    t_span: tuple[float, float],
    aux0: np.ndarray | None = None,
    method: str = "DOP853",
    rtol: float = 1e-10,
    atol: float = 1e-10,
    t_eval: np.ndarray | None = None,
    max_step: float = np.inf,
    events: Callable | Sequence[Callable] | None = None,
    dense_output: bool = False,
) -> ClosedLoopResult:
    """Integrate eq. (5) of [Do2008] under continuous-time feedback with ``solve_ivp``.

    The right-hand side is ``[vector_field(state, tau), aux_dot]`` with
    ``(tau, aux_dot) = feedback(t, state, aux)``. Events get ``(t, y)`` with ``y`` the flat
    ``[state.ravel(), aux]``. A non-finite ``tau`` or ``aux_dot`` (or a FloatingPointError
    in ``feedback``) makes the solver reject the step; if it cannot proceed the run stops
    with status :data:`STATUS_NONFINITE` and the samples so far, never an exception.
    """
    state0 = np.asarray(state0, dtype=float)
    if state0.ndim != 2 or state0.shape[1] != STATE_DIM:
        raise ConfigError(f"state0 must be (N, 5) [x, y, phi, v, w], got {state0.shape}")
    n = state0.shape[0]
    params = (
        plant_or_params.dynamics if isinstance(plant_or_params, IdealPlant) else plant_or_params
    )
    dyn = team_dynamics(params, n)
    n_state = n * STATE_DIM
    aux0_flat = None if aux0 is None else np.asarray(aux0, dtype=float).ravel()
    y0 = state0.ravel() if aux0_flat is None else np.concatenate([state0.ravel(), aux0_flat])
    first_nonfinite: list[float] = []

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        state = y[:n_state].reshape(n, STATE_DIM)
        aux = None if aux0_flat is None else y[n_state:]
        try:
            tau, aux_dot = feedback(t, state, aux)
        except FloatingPointError:
            tau, aux_dot = None, None
        ok = tau is not None and np.all(np.isfinite(tau))
        if aux0_flat is not None:
            ok = ok and aux_dot is not None and np.all(np.isfinite(aux_dot))
        if not ok:
            if not first_nonfinite:
                first_nonfinite.append(t)
            return np.full_like(y, np.nan)
        f = vector_field(state, np.asarray(tau, dtype=float), dyn).ravel()
        return f if aux0_flat is None else np.concatenate([f, np.asarray(aux_dot).ravel()])

    with np.errstate(all="ignore"):
        sol = solve_ivp(
            rhs,
            t_span,
            y0,
            method=method,
            rtol=rtol,
            atol=atol,
            t_eval=t_eval,
            max_step=max_step,
            events=events,
            dense_output=dense_output,
        )
    status, message = int(sol.status), str(sol.message)
    if status == -1 and first_nonfinite:
        status = STATUS_NONFINITE
        message = nonfinite_message(first_nonfinite[0], sol.t[-1] if sol.t.size else t_span[0])
    Y = sol.y.T
    return ClosedLoopResult(
        t=sol.t,
        state=Y[:, :n_state].reshape(-1, n, STATE_DIM),
        aux=None if aux0_flat is None else Y[:, n_state:],
        status=status,
        message=message,
        nfev=int(sol.nfev),
        t_events=sol.t_events,
        dense=None if sol.sol is None else (lambda times: sol.sol(times).T),
        t_nonfinite=first_nonfinite[0] if first_nonfinite else None,
    )
