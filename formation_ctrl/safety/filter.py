"""The barrier safety filter of one robot, from what it heard only (docs/safety.md).

Decentralised safety barrier certificates (Wang, Ames & Egerstedt, IEEE T-RO 2017, as in the
Robotarium): every robot solves its own small QP each control tick, from its own state,
the robots it heard (their poses; level 2 also their velocities) and the obstacles in its
disc, with the barriers of :mod:`formation_ctrl.safety.rows` on the point ahead of the
axle. Each robot takes half of every pair constraint (the other robot takes the other
half), all of every obstacle constraint.

- Level 1, :func:`filter_velocity` — for controllers that command [v, w]: the QP keeps
  h_dot >= -gamma h, i.e. for robot i and heard robot j ``-2 e_ij^T T x <= gamma h_ij / 2``
  and for obstacle k ``-n_k^T T x <= gamma h_ik``, the command x = [v, w] as close as
  possible to the request in the point's velocity (cost ||T (x - x_ref)||^2).
- Level 2, :func:`filter_torque` — for torque-level controllers (the paper's law): on the
  nominal eq. (5) (:class:`~formation_ctrl.safety.params.NominalDynamics`) the point's
  acceleration is affine in the torque, p_ddot = A tau + a; the QP keeps the exponential
  barrier h_ddot + 2 gamma h_dot + gamma^2 h >= 0 (double pole at -gamma) with |tau_k| <=
  torque_limit (and, optionally, the traction bound of :func:`torque_box`) as box
  constraints, tau as close as possible to the request.

If the barrier rows cannot all hold, the least-violating command is applied instead
(:func:`~formation_ctrl.safety.qp.solve_filter_qp`: rows relaxed by penalised slacks, the
box kept — so the torque is always one the motors can give) and :class:`FilterInfo` says
``infeasible`` (the runner logs the event ``filter_infeasible``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from formation_ctrl.controllers.base import SensedObstacles
from formation_ctrl.safety.params import BarrierParams, NominalDynamics
from formation_ctrl.safety.qp import SOLVER, solve_filter_qp
from formation_ctrl.safety.rows import torque_rows, velocity_rows


@dataclass(frozen=True)
class FilterInfo:
    """One robot's filter at one tick: the ``requested`` and ``filtered`` command (2,)
    ([v, w] or torques), the number of ``active`` barrier rows at the solution, the
    smallest barrier value ``min_barrier`` [m] (pairs ||p_i - p_j|| - D_ij, obstacles
    h_ik; negative: violated; +inf with nothing heard), ``infeasible`` (the
    least-violating command was applied) and ``certified``: every barrier is where the
    certificate guarantees it stays non-negative — h >= 0, and for level 2 also
    h_dot + gamma h >= 0 (a pair first heard while closing too fast is not, however
    feasible its QP). Sufficient, not necessary: an uncertified robot may still brake in
    time."""

    requested: np.ndarray
    filtered: np.ndarray
    active: int
    min_barrier: float
    infeasible: bool
    certified: bool


@dataclass(frozen=True)
class Situation:
    """What robot i knows when it filters its command: its own ``pose`` (3,) [x, y, phi]
    and ``vel`` (2,) [v, w], its safety radius ``R_lo`` [m]; the robots it heard this tick,
    ``heard_pose`` (k, 3), ``heard_vel`` (k, 2) (level 2 only) and their safety radii
    ``heard_R_lo`` (k,) [m]; the ``obstacles`` it sensed. Build it with :meth:`of`."""

    pose: np.ndarray
    vel: np.ndarray
    R_lo: float
    heard_pose: np.ndarray
    heard_vel: np.ndarray
    heard_R_lo: np.ndarray
    obstacles: SensedObstacles

    @classmethod
    def of(
        cls,
        pose,
        vel,
        R_lo: float,
        heard_pose=None,
        heard_vel=None,
        heard_R_lo=None,
        obstacles: SensedObstacles | None = None,
    ) -> Situation:
        """Arrays as float, nothing heard by default; ``heard_vel`` defaults to zeros."""
        heard_pose = np.zeros((0, 3)) if heard_pose is None else heard_pose
        heard_pose = np.asarray(heard_pose, dtype=float).reshape(-1, 3)
        k = heard_pose.shape[0]
        return cls(
            pose=np.asarray(pose, dtype=float),
            vel=np.asarray(vel, dtype=float),
            R_lo=float(R_lo),
            heard_pose=heard_pose,
            heard_vel=np.zeros((k, 2)) if heard_vel is None else np.asarray(heard_vel, float),
            heard_R_lo=np.zeros(k) if heard_R_lo is None else np.asarray(heard_R_lo, float),
            obstacles=SensedObstacles() if obstacles is None else obstacles,
        )


@dataclass(frozen=True)
class FilterQP:
    """One robot's QP: min 1/2 x^T P x + q^T x s.t. G x <= h, lb <= x <= ub (None: no
    bound), one row of G per barrier; ``min_barrier`` and ``certified`` as in
    :class:`FilterInfo`."""

    P: np.ndarray
    q: np.ndarray
    G: np.ndarray
    h: np.ndarray
    lb: np.ndarray | None
    ub: np.ndarray | None
    min_barrier: float
    certified: bool


def _obstacle_arrays(s: Situation) -> tuple[np.ndarray, np.ndarray]:
    ob = s.obstacles
    point = np.ascontiguousarray(ob.point, dtype=float).reshape(-1, 2)
    return point, np.ascontiguousarray(ob.distance, dtype=float).reshape(-1)


def velocity_qp(s: Situation, vel_request: np.ndarray, params: BarrierParams) -> FilterQP:
    """Level 1's QP in x = [v, w] for a robot in situation ``s`` asking ``vel_request``:
    the rows of :func:`~formation_ctrl.safety.rows.velocity_rows`, the cost
    ||T (x - x_ref)||^2."""
    x_ref = np.asarray(vel_request, dtype=float)
    l = params.projection_distance
    point, distance = _obstacle_arrays(s)
    G, h, value, certified = velocity_rows(
        s.pose,
        s.R_lo,
        s.heard_pose,
        s.heard_R_lo,
        point,
        distance,
        params.margin,
        l,
        params.barrier_gain,
    )
    c, si = np.cos(s.pose[2]), np.sin(s.pose[2])
    T = np.array([[c, -l * si], [si, l * c]])
    W = T.T @ T
    bounds = np.array([params.v_max or np.inf, params.w_max or np.inf])
    finite = bool(np.isfinite(bounds).any())
    return FilterQP(
        P=2.0 * W,
        q=-2.0 * W @ x_ref,
        G=G,
        h=h,
        lb=-bounds if finite else None,
        ub=bounds if finite else None,
        min_barrier=float(value),
        certified=bool(certified),
    )


def torque_qp(
    s: Situation,
    tau_request: np.ndarray,
    model: NominalDynamics,
    torque_limit: float | None,
    params: BarrierParams,
) -> FilterQP:
    """Level 2's QP in x = tau for a robot in situation ``s`` asking ``tau_request``, with
    its nominal ``model`` and its motors' ``torque_limit`` [N m] (None: unbounded): the rows
    of :func:`~formation_ctrl.safety.rows.torque_rows`, the cost ||tau - tau_ref||^2."""
    tau_ref = np.asarray(tau_request, dtype=float)
    point, distance = _obstacle_arrays(s)
    G, h, value, certified = torque_rows(
        s.pose,
        s.vel,
        s.R_lo,
        s.heard_pose,
        s.heard_vel,
        s.heard_R_lo,
        point,
        distance,
        params.margin,
        params.projection_distance,
        params.barrier_gain,
        model.r,
        model.b,
        model.c,
        model.m11bar,
        model.m22bar,
        model.D_bar,
    )
    lb, ub = torque_box(s.vel, model, torque_limit, params.wheel_force_limit)
    return FilterQP(
        P=2.0 * np.eye(2),
        q=-2.0 * tau_ref,
        G=G,
        h=h,
        lb=lb,
        ub=ub,
        min_barrier=float(value),
        certified=bool(certified),
    )


def torque_box(
    vel: np.ndarray,
    model: NominalDynamics,
    torque_limit: float | None,
    wheel_force_limit: float | None,
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(lb, ub) (2,) of level 2's torques: |tau_k| <= torque_limit and, with a traction
    bound, |tau_k - d_kk omega_k| <= r F (omega of eq. 4 at ``vel``); None: unbounded.
    Where the two do not meet (a wheel spun beyond what its motor holds), the torque box
    wins: the traction interval is moved inside it."""
    limit = np.inf if torque_limit is None else float(torque_limit)
    lo, hi = np.full(2, -limit), np.full(2, limit)
    if wheel_force_limit is not None:
        held = model.wheel_damping * model.wheel_speeds(vel)
        grip = model.r * float(wheel_force_limit)
        lo = np.minimum(np.maximum(lo, held - grip), hi)
        hi = np.maximum(np.minimum(hi, held + grip), lo)
    if not np.all(np.isfinite(np.concatenate([lo, hi]))):
        return None, None
    return lo, hi


def solve(
    qp: FilterQP, requested: np.ndarray, params: BarrierParams, solver: str = SOLVER
) -> tuple[np.ndarray, FilterInfo]:
    """The filtered command (2,) of ``qp`` and its :class:`FilterInfo` (``requested`` the
    command asked for). With no barrier row (nothing heard or sensed) and the request
    inside the box, the request is the QP's solution: returned as it is, unsolved."""
    requested = np.asarray(requested, dtype=float)
    inside = qp.lb is None or bool(np.all((qp.lb <= requested) & (requested <= qp.ub)))
    if qp.G.shape[0] == 0 and inside:
        x, active, feasible = requested.copy(), 0, True
    else:
        sol = solve_filter_qp(qp.P, qp.q, qp.G, qp.h, qp.lb, qp.ub, params.slack_weight, solver)
        x, active, feasible = sol.x, sol.active, sol.feasible
    info = FilterInfo(
        requested=requested,
        filtered=x,
        active=active,
        min_barrier=qp.min_barrier,
        infeasible=not feasible,
        certified=qp.certified,
    )
    return x, info


def filter_velocity(
    s: Situation, vel_request: np.ndarray, params: BarrierParams, solver: str = SOLVER
) -> tuple[np.ndarray, FilterInfo]:
    """Level 1: the filtered [v, w] (2,) of a robot in situation ``s`` that asks
    ``vel_request`` (2,) (module docstring)."""
    return solve(velocity_qp(s, vel_request, params), vel_request, params, solver)


def filter_torque(
    s: Situation,
    tau_request: np.ndarray,
    model: NominalDynamics,
    torque_limit: float | None,
    params: BarrierParams,
    solver: str = SOLVER,
) -> tuple[np.ndarray, FilterInfo]:
    """Level 2: the filtered wheel torques (2,) [N m] of a robot in situation ``s`` that
    asks ``tau_request`` (2,), on its nominal ``model`` within ``torque_limit`` [N m]."""
    qp = torque_qp(s, tau_request, model, torque_limit, params)
    return solve(qp, tau_request, params, solver)
