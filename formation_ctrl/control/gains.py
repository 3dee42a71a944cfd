"""Gains of the control law (eq. 22, 25, 38, 46 of [Do2008]) and the robot dimensions it knows.

:class:`Gains` holds the team's design constants, validated on construction; per-robot
constants (``k_i``, ``L_i``, ``Gamma_i``) may be one value for all or one per robot, the
pair constants ``a_ij, b_ij`` (eq. 22) one value or an (N, N) symmetric matrix.
:class:`RobotDims` holds what Assumption 1.3 lets the controller know: ``r, b``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from formation_ctrl.control.bump import make_bump
from formation_ctrl.control.psi import make_psi
from formation_ctrl.errors import ConfigError, FormationCtrlError

N_THETA = 8
"""Length of Theta_i (derivation.md §5)."""


def _finite(name: str, value: Any) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{name}: expected numbers, got {value!r}") from exc
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name}: must be finite, got {value!r}")
    return arr


def _spd(name: str, arr: np.ndarray, dim: int) -> np.ndarray:
    if arr.shape not in ((dim, dim),) and not (arr.ndim == 3 and arr.shape[1:] == (dim, dim)):
        raise ConfigError(
            f"{name}: expected shape ({dim}, {dim}) or (N, {dim}, {dim}), got {arr.shape}"
        )
    if not np.allclose(
        arr, np.swapaxes(arr, -1, -2), rtol=0.0, atol=1e-12 * max(1.0, np.abs(arr).max())
    ):
        raise ConfigError(f"{name}: must be symmetric")
    if np.linalg.eigvalsh(arr).min() <= 0.0:
        raise ConfigError(f"{name}: must be positive definite")
    return arr


@dataclass(frozen=True)
class RobotDims:
    """Assumption 1.3 of [Do2008]: wheel radius ``r`` and half axle ``b`` [m], scalar or (N,)."""

    r: float | np.ndarray
    b: float | np.ndarray

    def __post_init__(self) -> None:
        for name in ("r", "b"):
            arr = _finite(f"RobotDims.{name}", getattr(self, name))
            if arr.ndim > 1 or np.any(arr <= 0.0):
                raise ConfigError(
                    f"RobotDims.{name}: expected a positive scalar or (N,), got {arr!r}"
                )
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    def team(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``(r, b)`` as (n,) arrays."""
        try:
            return np.broadcast_to(self.r, (n,)), np.broadcast_to(self.b, (n,))
        except ValueError as exc:
            raise ConfigError(f"RobotDims has {np.size(self.r)} entries, team has {n}") from exc

    def row(self, i: int) -> RobotDims:
        """Robot ``i``'s own dimensions."""
        return RobotDims(
            r=float(self.r if self.r.ndim == 0 else self.r[i]),
            b=float(self.b if self.b.ndim == 0 else self.b[i]),
        )


@dataclass(frozen=True)
class Gains:
    """Design constants of [Do2008], validated on construction (ConfigError on bad input).

    ``k0``: eq. (25), scalar > 0 (condition (26) depends on the reference and is checked by
    the scenario); ``k``: ``k_i`` of eq. (38), scalar or (N,), > 0; ``L``: ``L_i`` of eq. (46),
    (2, 2) or (N, 2, 2) symmetric positive definite; ``Gamma``: ``Gamma_i`` of eq. (46),
    (8, 8) or (N, 8, 8) symmetric positive definite; ``psi``: "arctan" or "tanh" (eq. 26);
    ``bump``: "polynomial" (eq. 14 with f = y^p, order ``p`` >= 3) or "smooth" (f = exp(-1/y),
    ``p`` None or left at its default, stored as None); ``a_ij < b_ij``
    (eq. 22) [m], scalars or (N, N) symmetric (diagonal ignored).
    """

    k0: float
    k: float | np.ndarray
    L: np.ndarray
    Gamma: np.ndarray
    psi: str = "arctan"
    bump: str = "polynomial"
    p: int | None = 4
    a_ij: float | np.ndarray | None = None
    b_ij: float | np.ndarray | None = None
    psi_fn: Any = field(init=False, repr=False, compare=False)
    bump_fn: Any = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        k0 = _finite("Gains.k0", self.k0)
        if k0.ndim != 0 or k0 <= 0.0:
            raise ConfigError(f"Gains.k0: expected a positive scalar, got {self.k0!r}")
        k = _finite("Gains.k", self.k)
        if k.ndim > 1 or np.any(k <= 0.0):
            raise ConfigError(f"Gains.k: expected a positive scalar or (N,), got {self.k!r}")
        L = _spd("Gains.L", _finite("Gains.L", self.L), 2)
        Gamma = _spd("Gains.Gamma", _finite("Gains.Gamma", self.Gamma), N_THETA)
        smooth = self.bump == "smooth"
        if smooth and self.p not in (None, 4):
            raise ConfigError(
                f"Gains.p: the smooth bump is C-infinity and takes no p, got {self.p!r}"
            )
        if not smooth and (
            isinstance(self.p, bool) or not isinstance(self.p, int | np.integer) or self.p < 3
        ):
            raise ConfigError(f"Gains.p: expected an integer >= 3 (Definition 1), got {self.p!r}")
        if self.a_ij is None or self.b_ij is None:
            raise ConfigError("Gains: a_ij and b_ij (eq. 22) are required")
        a, b = _finite("Gains.a_ij", self.a_ij), _finite("Gains.b_ij", self.b_ij)
        for name, arr in (("a_ij", a), ("b_ij", b)):
            if arr.ndim not in (0, 2) or (arr.ndim == 2 and arr.shape[0] != arr.shape[1]):
                raise ConfigError(
                    f"Gains.{name}: expected a scalar or (N, N), got shape {arr.shape}"
                )
            if arr.ndim == 2 and not np.array_equal(arr, arr.T):
                raise ConfigError(f"Gains.{name}: must be symmetric (beta_ij = beta_ji, eq. 21)")
        off = ~np.eye(a.shape[0], dtype=bool) if a.ndim == 2 else True
        a_off, b_off = np.broadcast_arrays(a, b)
        if np.any((a_off <= 0.0) & off) or np.any((a_off >= b_off) & off):
            raise ConfigError("Gains: need 0 < a_ij < b_ij for every pair (eq. 22)")
        per_robot = ((k, 1), (L, 3), (Gamma, 3), (a, 2), (b, 2))
        sizes = {arr.shape[0] for arr, nd in per_robot if arr.ndim == nd}
        if len(sizes) > 1:
            raise ConfigError(
                f"Gains: per-robot entries disagree on the team size: {sorted(sizes)}"
            )
        try:
            psi_fn = make_psi(self.psi)
            bump_fn = make_bump(self.bump, None if smooth else int(self.p))
        except FormationCtrlError as exc:
            raise ConfigError(f"Gains: {exc}") from exc
        for name, arr in (
            ("k0", k0),
            ("k", k),
            ("L", L),
            ("Gamma", Gamma),
            ("a_ij", a),
            ("b_ij", b),
        ):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "p", None if smooth else int(self.p))
        object.__setattr__(self, "psi_fn", psi_fn)
        object.__setattr__(self, "bump_fn", bump_fn)

    @property
    def n(self) -> int | None:
        """The team size fixed by per-robot entries, or None if every entry is shared."""
        for arr, nd in ((self.k, 1), (self.L, 3), (self.Gamma, 3), (self.a_ij, 2), (self.b_ij, 2)):
            if arr.ndim == nd:
                return int(arr.shape[0])
        return None

    def check_team(self, n: int) -> None:
        """Raise ConfigError unless the per-robot entries fit a team of ``n``."""
        if self.n is not None and self.n != n:
            raise ConfigError(f"Gains are for {self.n} robots, the team has {n}")

    def robot_k(self, i: int | np.ndarray) -> np.ndarray:
        """``k_i`` for robot index/indices ``i``."""
        return self.k if self.k.ndim == 0 else self.k[i]

    def robot_L(self, i: int) -> np.ndarray:
        """``L_i`` (2, 2)."""
        return self.L if self.L.ndim == 2 else self.L[i]

    def robot_Gamma(self, i: int) -> np.ndarray:
        """``Gamma_i`` (8, 8)."""
        return self.Gamma if self.Gamma.ndim == 2 else self.Gamma[i]

    def pair_ab(self, i: np.ndarray, j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(a_ij, b_ij)`` for index arrays ``i, j`` of equal shape (or broadcastable),
        fresh arrays of their broadcast shape (a shared value filled in, a matrix indexed)."""
        shape = np.broadcast(i, j).shape

        def pair(x: np.ndarray) -> np.ndarray:
            return np.full(shape, x) if x.ndim == 0 else np.asarray(x[i, j])

        return pair(self.a_ij), pair(self.b_ij)
