"""The filter's small QPs, solved by a well-kept library through ``qpsolvers``.

Every QP here is  min_x 1/2 x^T P x + q^T x  s.t.  G x <= h,  lb <= x <= ub  with two
unknowns and one row of G per barrier. The backend is :data:`SOLVER` (DAQP, a dual
active-set solver made for small dense QPs: the fastest and the most accurate of the four
compared at this size, ``python benchmarks/safety_qp.py``; docs/safety.md has the numbers).

When the barrier rows cannot all hold (inside the box), :func:`solve_filter_qp` solves the
*least-violating* problem instead: one slack s_k >= 0 per row, G x <= h + s, with the
penalty ``slack_weight`` (sum s_k^2) added to the cost; it always has a solution while the
box is non-empty, and the result says it was infeasible.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import qpsolvers

SOLVER = "daqp"
ACTIVE_TOL = 1e-7
"""A row counts as active when G x - h > -ACTIVE_TOL (1 + |h|)."""


@dataclass(frozen=True)
class QPSolution:
    """``x`` the solution; ``feasible`` False when the least-violating problem was solved
    instead (``slack`` (m,) the violation of each row, else zeros); ``active`` the number
    of rows of G that hold with equality at ``x``."""

    x: np.ndarray
    feasible: bool
    slack: np.ndarray
    active: int


def solve_qp(
    P: np.ndarray,
    q: np.ndarray,
    G: np.ndarray | None,
    h: np.ndarray | None,
    lb: np.ndarray | None = None,
    ub: np.ndarray | None = None,
    solver: str = SOLVER,
) -> np.ndarray | None:
    """The QP's minimiser, or None if the backend finds it infeasible (or fails)."""
    if G is not None and G.shape[0] == 0:
        G = h = None
    return qpsolvers.solve_qp(P, q, G, h, lb=lb, ub=ub, solver=solver)


def solve_filter_qp(
    P: np.ndarray,
    q: np.ndarray,
    G: np.ndarray,
    h: np.ndarray,
    lb: np.ndarray | None = None,
    ub: np.ndarray | None = None,
    slack_weight: float = 1e6,
    solver: str = SOLVER,
) -> QPSolution:
    """Solve the filter's QP; if it is infeasible, the least-violating one (module docstring)."""
    m, n = G.shape
    x = solve_qp(P, q, G, h, lb, ub, solver)
    if x is not None:
        return QPSolution(x=x, feasible=True, slack=np.zeros(m), active=_active(G, h, x))
    # variables [x, s]: cost + slack_weight |s|^2, G x - s <= h, s >= 0
    P_s = np.zeros((n + m, n + m))
    P_s[:n, :n] = P
    P_s[n:, n:] = 2.0 * slack_weight * np.eye(m)
    q_s = np.concatenate([q, np.zeros(m)])
    G_s = np.hstack([G, -np.eye(m)])
    inf = np.full(n, np.inf)
    lb_s = np.concatenate([-inf if lb is None else lb, np.zeros(m)])
    ub_s = np.concatenate([inf if ub is None else ub, np.full(m, np.inf)])
    z = solve_qp(P_s, q_s, G_s, h, lb_s, ub_s, solver)
    if z is None:  # only with an empty box: keep the requested command inside it
        raise ValueError("solve_filter_qp: the least-violating QP failed (empty bounds?)")
    x, s = z[:n], np.maximum(z[n:], 0.0)
    return QPSolution(x=x, feasible=False, slack=s, active=_active(G, h + s, x))


def _active(G: np.ndarray, h: np.ndarray, x: np.ndarray) -> int:
    return int(np.count_nonzero(G @ x - h > -ACTIVE_TOL * (1.0 + np.abs(h))))
