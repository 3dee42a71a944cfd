"""Rigid-body mass properties: move an inertial into a common frame and combine several.

Pure functions, SI units. A :class:`MassProperties` holds a mass [kg], its centre of mass
``com`` (3,) [m] and its inertia tensor (3, 3) [kg m^2] about that centre, both expressed
in one reference frame. These feed the lumped terms of eq. (3) of [Do2008]
(``m_c, I_c, a, m_w, I_w, I_m``) when a robot is imported from a URDF.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MassProperties:
    """Mass [kg], centre of mass (3,) [m], inertia about the centre of mass (3, 3) [kg m^2]."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray


def in_frame(mass: float, pose: np.ndarray, inertia_local: np.ndarray) -> MassProperties:
    """An inertial given in its own frame, expressed in the reference frame.

    ``pose`` (4, 4) places the inertial frame in the reference frame (rotation R,
    translation t): the centre of mass is t and the inertia rotates as R I R^T.
    """
    R = pose[:3, :3]
    return MassProperties(
        mass=float(mass), com=np.array(pose[:3, 3], dtype=float), inertia=R @ inertia_local @ R.T
    )


def shift_inertia(mass: float, inertia_com: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """Parallel-axis theorem: inertia about a point at ``-offset`` from the centre of mass.

    ``offset`` is (centre of mass) - (new point); returns I + m (|d|^2 E - d d^T).
    """
    d = np.asarray(offset, dtype=float)
    return inertia_com + mass * (float(d @ d) * np.eye(3) - np.outer(d, d))


def combine(parts: Iterable[MassProperties]) -> MassProperties:
    """Mass properties of rigidly joined parts, all in one reference frame.

    Total mass, mass-weighted centre of mass, and the sum of every part's inertia moved
    to the common centre by :func:`shift_inertia`. Raises ``ValueError`` if the total
    mass is not positive.
    """
    parts = list(parts)
    mass = sum(p.mass for p in parts)
    if not mass > 0.0:
        raise ValueError(f"total mass {mass} kg is not positive")
    com = sum(p.mass * p.com for p in parts) / mass
    inertia = sum(shift_inertia(p.mass, p.inertia, p.com - com) for p in parts)
    return MassProperties(mass=float(mass), com=np.asarray(com, dtype=float), inertia=inertia)


def moment_about_line(body: MassProperties, point: np.ndarray, axis: np.ndarray) -> float:
    """Moment of inertia [kg m^2] about the line through ``point`` along ``axis``.

    u^T I u + m * (distance from the centre of mass to the line)^2, with u = axis/|axis|.
    """
    u = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    d = body.com - np.asarray(point, dtype=float)
    d_perp = d - (d @ u) * u
    return float(u @ body.inertia @ u + body.mass * (d_perp @ d_perp))


def is_physical(inertia: np.ndarray, rtol: float = 1e-9) -> bool:
    """True if a symmetric inertia tensor has positive principal moments obeying the
    triangle inequality (each moment <= the sum of the other two, to ``rtol``); False
    for a tensor that is not finite."""
    if not np.all(np.isfinite(inertia)):
        return False
    if not np.allclose(inertia, inertia.T, rtol=0.0, atol=rtol * float(np.abs(inertia).max())):
        return False
    moments = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    if moments[0] <= 0.0:
        return False
    total = float(moments.sum())
    return bool(np.all(moments <= total - moments + rtol * total))
