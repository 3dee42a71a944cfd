"""The typed records the compiled stages of [Do2008] take (:mod:`.stages`).

Each record is a :class:`typing.NamedTuple`, which numba types field by field (an array
field keeps its dtype, dimension and layout) and keeps in its on-disk cache like a plain
tuple; a compiled caller builds them with the same constructor. The outputs are the numpy
stages' own records (:class:`.stage_one.StageOne` with its :class:`.stage_one.PairTerms`,
:class:`.stage_two.StageTwo`), the messages of exchange 2 :class:`.stage_two.StageOneHeard`:
the compiled stages write into the arrays they hold.

M robots on axis 0, K neighbour slots (the padded layout of
:mod:`formation_ctrl.control.neighbours`). Every array is float64 and C-contiguous except
``TickInputs.mask`` (bool); a caller passes the same dtypes and dimensions every time (a
new combination is a new compilation).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from formation_ctrl.control.bump import PolynomialBump
from formation_ctrl.control.psi import PSI_NAMES, Psi
from formation_ctrl.reference import ReferenceSample

PSI_ARCTAN = PSI_NAMES.index("arctan")
"""``StageOneConstants.psi`` of psi = arctan (eq. 25)."""
PSI_TANH = PSI_NAMES.index("tanh")
"""``StageOneConstants.psi`` of psi = tanh (eq. 25)."""

# The reference sample as one vector (``TickInputs.ref``, (REF_SIZE,)): the offsets of its
# parts, eq. (8)-(9) of [Do2008]; q_od and its three rates (2 values each), then scalars.
REF_Q_OD, REF_Q_OD_DOT, REF_Q_OD_DDOT, REF_Q_OD_DDDOT = 0, 2, 4, 6
REF_COS_PHI_OD, REF_SIN_PHI_OD, REF_PHI_OD = 8, 9, 10
REF_U_OD, REF_U_OD_DOT, REF_U_OD_DDOT = 11, 12, 13
REF_SIZE = 14


class StageOneConstants(NamedTuple):
    """Stage I's constants (eq. 13-14, 25; docs/derivation.md §1-§3).

    ``k0`` the gain of (25); ``psi`` its code (:data:`PSI_ARCTAN`, :data:`PSI_TANH`); the
    polynomial bump's ``p``, ``K = (2p+1)!/(p!)^2`` and ``binom`` (2p+2,) the binomials
    ``C(2p+1, j)`` (:class:`.bump.PolynomialBump`'s ``K`` and ``binom``).
    """

    k0: float
    psi: int
    p: int
    K: float
    binom: np.ndarray


class StageTwoConstants(NamedTuple):
    """Stage II's constants (eq. 25, 38, 46; docs/derivation.md §4-§5).

    ``k0`` the gain of (25); per robot ``k`` (M,) of (38), ``L`` (M, 2, 2) and ``Gamma``
    (M, n, n) of (46), ``r``, ``b`` (M,) wheel radius and half axle [m].
    """

    k0: float
    k: np.ndarray
    L: np.ndarray
    Gamma: np.ndarray
    r: np.ndarray
    b: np.ndarray


class TickInputs(NamedTuple):
    """One tick's exchange 1 and the robots' own state (docs/derivation.md §6).

    ``pose`` (M, 3) [x, y, phi], ``vel`` (M, 2) [v, w], ``offset`` (M, 2) l_i (eq. 8) [m];
    the neighbours in the padded layout: ``mask`` (M, K) bool, ``q_j`` (M, K, 2) [m],
    ``phi_j``, ``v_j``, ``w_j`` (M, K), ``a_ij``, ``b_ij`` (M, K) of eq. (22) [m]; ``ref``
    (REF_SIZE,) the reference sample (:func:`ref_vector`).
    """

    pose: np.ndarray
    vel: np.ndarray
    offset: np.ndarray
    mask: np.ndarray
    q_j: np.ndarray
    phi_j: np.ndarray
    v_j: np.ndarray
    w_j: np.ndarray
    a_ij: np.ndarray
    b_ij: np.ndarray
    ref: np.ndarray


def stage_one_constants(k0: float, psi: Psi, bump: PolynomialBump) -> StageOneConstants:
    """The record of ``k0``, ``psi`` (arctan or tanh) and the polynomial ``bump``."""
    code = PSI_ARCTAN if psi.name == "arctan" else PSI_TANH
    return StageOneConstants(k0=float(k0), psi=code, p=bump.p, K=bump.K, binom=bump.binom)


def ref_vector(ref: ReferenceSample, out: np.ndarray) -> np.ndarray:
    """Eq. (8)-(9): ``ref`` written into ``out`` (REF_SIZE,) in the layout of the
    ``REF_*`` offsets; returns ``out``. ``cos phi_od, sin phi_od`` are numpy's, exactly
    those of :func:`.stage_one.virtual_controls`."""
    phi = ref.phi_od
    out[REF_Q_OD : REF_Q_OD + 2] = ref.q_od
    out[REF_Q_OD_DOT : REF_Q_OD_DOT + 2] = ref.q_od_dot
    out[REF_Q_OD_DDOT : REF_Q_OD_DDOT + 2] = ref.q_od_ddot
    out[REF_Q_OD_DDDOT : REF_Q_OD_DDDOT + 2] = ref.q_od_dddot
    out[REF_COS_PHI_OD], out[REF_SIN_PHI_OD], out[REF_PHI_OD] = np.cos(phi), np.sin(phi), phi
    out[REF_U_OD], out[REF_U_OD_DOT], out[REF_U_OD_DDOT] = ref.u_od, ref.u_od_dot, ref.u_od_ddot
    return out
