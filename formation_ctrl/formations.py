"""Generators of initial poses, formation offsets and headings (Section V of [Do2008])."""

from __future__ import annotations

import numpy as np


def paper_rings(
    n: int = 10, outer_radius: float = 9.0, inner_radius: float = 5.0, per_ring: int = 6
) -> np.ndarray:
    """Initial positions of Section V: (N, 2) [m].

    Robot i (1-based) sits at R0 [sin((i-1) 2 pi / 6), cos((i-1) 2 pi / 6)] with R0 = 9 for
    i = 1..6 and R0 = 5 for i = 7..N. Generalised: the first ``per_ring`` robots on the outer
    ring, the rest on the inner ring, the angle index running on modulo ``per_ring``.
    """
    i = np.arange(n)
    radius = np.where(i < per_ring, outer_radius, inner_radius)
    angle = (i % per_ring) * 2.0 * np.pi / per_ring
    return np.column_stack([radius * np.sin(angle), radius * np.cos(angle)])


def polygon_offsets(n: int, radius: float = 10.0) -> np.ndarray:
    """Formation offsets l_i of Section V, eq. (8): (N, 2) [m], world frame.

    l_i = radius [sin((i-1) 2 pi / N), cos((i-1) 2 pi / N)]: a regular N-gon about q_od.
    """
    angle = np.arange(n) * 2.0 * np.pi / n
    return np.column_stack([radius * np.sin(angle), radius * np.cos(angle)])


def random_headings(n: int, seed: int) -> np.ndarray:
    """Initial headings drawn uniformly in [0, 2 pi) (Section V): (N,) [rad].

    Drawn with ``numpy.random.default_rng(seed).uniform(0, 2 pi, n)``, so a seed names the
    same headings on every machine.
    """
    return np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, n)


def headings_near(phi: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Represent each heading within (centre - pi, centre + pi] (derivation.md §3 [choice])."""
    return centre - np.remainder(centre - phi + np.pi, 2.0 * np.pi) + np.pi
