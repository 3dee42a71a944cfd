"""Who robot i hears, in the padded layout the vectorised law works on.

Every function of the law takes robot quantities with the robot on axis 0 (M robots) and
neighbour quantities in an (M, K) layout: slot ``(m, k)`` holds robot m's k-th heard
neighbour, ``mask[m, k]`` says whether the slot is real (K = the largest neighbour count).
The team path (M = N) gathers the slots from the team's arrays; the per-robot path
(M = 1) fills them from the messages the robot heard. Sums over neighbours go slot by
slot in order (:func:`sum_neighbours`), so that padding never changes a result, not even
by a rounding: a robot's output does not depend on how many slots other robots need.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PaddedNeighbours:
    """The neighbours' exchange-1 data (derivation.md §6) in the padded layout.

    ``mask`` (M, K) bool; ``q`` (M, K, 2) positions of P0 [m]; ``phi`` (M, K) headings
    [rad]; ``v``, ``w`` (M, K) [m/s, rad/s]; ``a``, ``b`` (M, K): ``a_ij, b_ij`` of eq. (22)
    [m]. Padded slots hold arbitrary finite values and are masked out.
    """

    mask: np.ndarray
    q: np.ndarray
    phi: np.ndarray
    v: np.ndarray
    w: np.ndarray
    a: np.ndarray
    b: np.ndarray


def padded_indices(neighbours: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, N) bool "i hears j" -> ``(idx, mask)`` (N, K): robot i's heard j's in index order.

    ``idx[i, k]`` is the k-th heard robot of i (padding slots point at an arbitrary robot),
    ``mask[i, k]`` whether the slot is real; K = max_i (number heard by i).
    """
    nbr = np.asarray(neighbours, dtype=bool)
    K = int(nbr.sum(axis=1).max(initial=0))
    idx = np.argsort(~nbr, axis=1, kind="stable")[:, :K]
    return idx, np.take_along_axis(nbr, idx, axis=1)


def sum_neighbours(x: np.ndarray) -> np.ndarray:
    """Sum over the padded neighbour axis 1, slot by slot in order (see the module note)."""
    if x.shape[1] == 0:
        return np.zeros(x.shape[:1] + x.shape[2:])
    acc = x[:, 0].copy()
    for k in range(1, x.shape[1]):
        acc += x[:, k]
    return acc


def dot2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Inner product over the last axis of length 2."""
    return (a * b).sum(axis=-1)


def cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """2-D cross product ``a_x b_y - a_y b_x`` over the last axis."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def vec2(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Stack two arrays of one shape into 2-vectors on a new last axis."""
    out = np.empty((*np.shape(x), 2))
    out[..., 0] = x
    out[..., 1] = y
    return out


_PERP = np.array([-1.0, 1.0])


def perp2(h: np.ndarray) -> np.ndarray:
    """Rotate 2-vectors on the last axis by +pi/2: [x, y] -> [-y, x]."""
    return h[..., ::-1] * _PERP
