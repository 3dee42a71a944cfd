"""The bounded function psi of [Do2008], eq. (25)-(26).

``u_i = -k0 u_od^2 Psi(Omega_i) + q_od_dot`` (eq. 25) applies psi elementwise. psi must be
odd, bounded by ``rho_1``, increasing, with ``psi(0) = 0`` and ``psi'(0) = 1``, and at least
three times differentiable; the paper names ``arctan`` and ``tanh``. The law needs psi,
psi' and psi'' (derivation.md §4).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from formation_ctrl.errors import ConfigError

ArrayFn = Callable[[np.ndarray], np.ndarray]


def _arctan_d1(x: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + x**2)


def _arctan_d2(x: np.ndarray) -> np.ndarray:
    return -2.0 * x / (1.0 + x**2) ** 2


def _sech2(x: np.ndarray) -> np.ndarray:
    """``1 - tanh(x)^2 = (1/cosh x)^2``: no cancellation for large |x|, never above 1."""
    with np.errstate(over="ignore"):  # cosh overflows beyond |x| ~ 710: sech^2 = 0 there
        return (1.0 / np.cosh(x)) ** 2


def _tanh_d2(x: np.ndarray) -> np.ndarray:
    return -2.0 * np.tanh(x) * _sech2(x)


@dataclass(frozen=True)
class Psi:
    """psi of eq. (25)-(26) of [Do2008]: ``name``, ``rho_1 = sup |psi|`` and psi, psi', psi''."""

    name: str
    rho_1: float
    _value: ArrayFn = field(repr=False)
    _d1: ArrayFn = field(repr=False)
    _d2: ArrayFn = field(repr=False)

    def value(self, x) -> np.ndarray:
        """Eq. (25): ``psi(x)``, elementwise."""
        return self._value(np.asarray(x, dtype=float))

    def d1(self, x) -> np.ndarray:
        """``psi'(x)``, elementwise (> 0, equal to 1 at 0)."""
        return self._d1(np.asarray(x, dtype=float))

    def d2(self, x) -> np.ndarray:
        """``psi''(x)``, elementwise: ``-2x/(1+x^2)^2`` (arctan), ``-2 tanh x sech^2 x`` (tanh)."""
        return self._d2(np.asarray(x, dtype=float))


PSI_NAMES = ("arctan", "tanh")


def make_psi(name: str) -> Psi:
    """The psi of eq. (25)-(26) of [Do2008] named ``name``: ``"arctan"`` or ``"tanh"``."""
    if name == "arctan":
        return Psi("arctan", float(np.pi / 2.0), np.arctan, _arctan_d1, _arctan_d2)
    if name == "tanh":
        return Psi("tanh", 1.0, np.tanh, _sech2, _tanh_d2)
    raise ConfigError(f"unknown psi {name!r}; valid names: {', '.join(PSI_NAMES)}")


def k0_bound(psi: Psi, u_od_max: float) -> float:
    """Condition (26) of [Do2008]: the supremum ``1 / (2 rho_1 u_od_max)`` [s/m] of k0.

    The condition is strict: a valid gain satisfies ``k0 < k0_bound(psi, u_od_max)``.
    """
    if not np.isfinite(u_od_max) or u_od_max <= 0.0:
        raise ValueError(f"condition (26) needs a finite u_od_max > 0, got {u_od_max!r}")
    return 1.0 / (2.0 * psi.rho_1 * u_od_max)
