"""From a validated :class:`ScenarioSpec` to per-robot numpy arrays (robot on axis 0).

Each function checks what pydantic cannot see alone — that a list has one entry per robot,
that names are unique, that a matrix is symmetric positive definite — and raises a
one-line :class:`ScenarioError` at the YAML path of the offending value.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from formation_ctrl.formations import paper_rings, polygon_offsets, random_headings
from formation_ctrl.scenario.errors import Loc, ScenarioError
from formation_ctrl.scenario.schema import Grid, PaperRings, Polygon, ScenarioSpec

DENSE_PAIR_LIMIT = 2000
"""Above this many robots, a_ij / b_ij must be one value for every pair (no N x N matrix)."""


def per_robot(value: float | Sequence, n: int, source: str, loc: Loc) -> np.ndarray:
    """A scalar for everyone or a list of one value per robot -> (n,) array."""
    if isinstance(value, list):
        if len(value) != n:
            raise ScenarioError(
                source, loc, f"{len(value)} values", f"one per robot (team.count = {n})"
            )
        return np.array(value, dtype=float)
    return np.full(n, float(value))


def per_robot_rows(value: list, n: int, width: int, source: str, loc: Loc) -> np.ndarray:
    """One row of ``width`` numbers for everyone, or one per robot -> (n, width) array."""
    arr = np.array(value, dtype=float)
    if arr.ndim == 1:
        return np.tile(arr, (n, 1))
    if arr.shape[0] != n:
        raise ScenarioError(
            source, loc, f"{arr.shape[0]} rows", f"one per robot (team.count = {n})"
        )
    return arr


def layout(spec: object, n: int, source: str, loc: Loc) -> np.ndarray:
    """A position/offset layout (generator or explicit list) -> (n, 2) [m]."""
    if isinstance(spec, PaperRings):
        return paper_rings(n, spec.outer_radius, spec.inner_radius, spec.per_ring)
    if isinstance(spec, Polygon):
        return polygon_offsets(n, spec.radius) + np.array(spec.center)
    if isinstance(spec, Grid):
        i = np.arange(n)
        grid = np.column_stack(
            [(i % spec.columns) * spec.spacing, (i // spec.columns) * spec.row_spacing]
        )
        return grid + np.array(spec.origin)
    assert isinstance(spec, list)
    if len(spec) != n:
        raise ScenarioError(
            source, loc, f"{len(spec)} points", f"one [x, y] per robot (team.count = {n})"
        )
    return np.array(spec, dtype=float)


def names(spec: ScenarioSpec, source: str) -> tuple[str, ...]:
    """Robot names: given (unique, one per robot) or ``robot_00``, ``robot_01``, …"""
    n = spec.team.count
    if spec.team.names is None:
        width = max(2, len(str(n - 1)))
        return tuple(f"robot_{i:0{width}d}" for i in range(n))
    given = spec.team.names
    if len(given) != n:
        raise ScenarioError(
            source, ("team", "names"), f"{len(given)} names", f"one per robot (team.count = {n})"
        )
    seen: dict[str, int] = {}
    for i, name in enumerate(given):
        if name in seen:
            raise ScenarioError(
                source,
                ("team", "names", i),
                f"'{name}' again (also names[{seen[name]}])",
                "unique names",
            )
        seen[name] = i
    return tuple(given)


def headings(spec: ScenarioSpec, seed: int, source: str) -> np.ndarray:
    """phi_i(t0) [rad] as drawn from ``seed`` (Section V) or given (derivation.md §3)."""
    h, n = spec.team.headings, spec.team.count
    loc = ("team", "headings")
    if h.mode == "explicit":
        if h.values is None:
            raise ScenarioError(
                source, (*loc, "values"), "missing", "required when mode is 'explicit'"
            )
        if len(h.values) != n:
            raise ScenarioError(
                source,
                (*loc, "values"),
                f"{len(h.values)} values",
                f"one per robot (team.count = {n})",
            )
        return np.array(h.values, dtype=float)
    if h.values is not None:
        raise ScenarioError(
            source,
            (*loc, "values"),
            f"values with mode '{h.mode}'",
            "values only with mode 'explicit'",
        )
    return random_headings(n, seed)


def theta_fractions(spec: ScenarioSpec, source: str) -> tuple[float | None, np.ndarray | None]:
    """``(fraction, None)`` or ``(None, values (N, 8))`` of theta_hat0 — exactly one given."""
    th, n = spec.team.theta_hat0, spec.team.count
    loc = ("team", "theta_hat0")
    if (th.fraction is None) == (th.values is None):
        found = "both 'fraction' and 'values'" if th.fraction is not None else "neither"
        raise ScenarioError(source, loc, found, "exactly one of 'fraction' or 'values'")
    if th.fraction is not None:
        return th.fraction, None
    return None, per_robot_rows(th.values, n, 8, source, (*loc, "values"))


def spd_matrix(value: float | list, dim: int, source: str, loc: Loc) -> np.ndarray:
    """A gain given as a number (x I), a diagonal or a full matrix -> (dim, dim), checked
    symmetric positive definite."""
    if not isinstance(value, list):
        return float(value) * np.eye(dim)
    arr = np.array(value, dtype=float)
    if arr.ndim == 1:
        return np.diag(arr)
    scale = max(1.0, float(np.abs(arr).max()))
    if not np.allclose(arr, arr.T, rtol=0.0, atol=1e-12 * scale):
        raise ScenarioError(
            source, loc, "a non-symmetric matrix", "a symmetric positive-definite matrix"
        )
    low = float(np.linalg.eigvalsh(arr).min())
    if low <= 0.0:
        raise ScenarioError(
            source, loc, f"smallest eigenvalue {low:.6g}", "a symmetric positive-definite matrix"
        )
    return arr


def pair_matrix(
    value: float | list | None, default: np.ndarray | float, n: int, source: str, loc: Loc
) -> np.ndarray:
    """a_ij or b_ij of eq. (22) as an (n, n) array: the Section V default, one number for
    every pair, or an explicit symmetric matrix. A shared value is a read-only broadcast
    view (no N^2 memory)."""
    if value is None:
        out = default
    elif isinstance(value, list):
        rows = {len(row) for row in value}
        if len(value) != n or rows != {n}:
            raise ScenarioError(
                source,
                loc,
                f"{len(value)} rows of {sorted(rows)} numbers",
                f"an N x N matrix with N = {n}",
            )
        out = np.array(value, dtype=float)
        if not np.array_equal(out, out.T):
            i, j = np.argwhere(out != out.T)[0]
            raise ScenarioError(
                source,
                (*loc, int(i), int(j)),
                f"{out[i, j]} but [{j}][{i}] is {out[j, i]}",
                "a symmetric matrix (beta_ij = beta_ji, eq. 21)",
            )
    else:
        out = float(value)
    if np.ndim(out) == 0:
        return np.broadcast_to(np.float64(out), (n, n))
    if n > DENSE_PAIR_LIMIT:
        raise ScenarioError(
            source,
            loc,
            f"different values for the pairs of {n} robots",
            f"one value for every pair above {DENSE_PAIR_LIMIT} robots",
        )
    return np.asarray(out, dtype=float)


def default_pairs(
    R_lo: np.ndarray, R_hi: np.ndarray
) -> tuple[np.ndarray | float, np.ndarray | float]:
    """Section V: a_ij = R_lo_i + R_lo_j, b_ij = min(R_hi_i, R_hi_j) (scalars when uniform)."""
    a: np.ndarray | float = (
        2.0 * float(R_lo[0]) if np.all(R_lo == R_lo[0]) else R_lo[:, None] + R_lo[None, :]
    )
    b: np.ndarray | float = (
        float(R_hi[0]) if np.all(R_hi == R_hi[0]) else np.minimum(R_hi[:, None], R_hi[None, :])
    )
    return a, b
