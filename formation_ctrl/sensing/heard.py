"""Who hears whom: the sensing/communication disc of [Do2008], Assumption 1.

Robot i hears robot j (j != i) iff P0 of j lies strictly inside i's disc:
``||q_i - q_j|| < R_hi_i`` (derivation.md §0). With different radii the relation is
asymmetric. The pairs come from the one pair search (:func:`.pairs.close_pairs`, radius
per robot), whose ``hypot(dx, dy)`` then decides each direction.

Two layouts of the same relation (:class:`Heard`):
- ``index`` (N, K) int, the neighbours of receiver i in ascending order in
  ``index[i, :count[i]]``, padded with -1 (K = the largest count, at least 1), and
  ``count`` (N,): for vectorised code and for building per-robot message lists;
- ``dense()`` (N, N) bool, ``dense()[i, j]`` = "i hears j": for small teams.

Noise, delay and message loss on top of this relation: :mod:`.channel`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TypeVar

import numpy as np

from formation_ctrl.errors import ConfigError
from formation_ctrl.sensing.pairs import close_pairs

T = TypeVar("T")


@dataclass(frozen=True)
class Heard:
    """Who hears whom at one instant, as a padded index layout.

    ``index``: (N, K) int, row i = the senders receiver i hears, ascending, padded with
    -1; ``count``: (N,) int, the number of valid entries of each row.
    """

    index: np.ndarray
    count: np.ndarray

    @property
    def n(self) -> int:
        return self.index.shape[0]

    @cached_property
    def mask(self) -> np.ndarray:
        """(N, K) bool: True where ``index`` holds a sender, False on padding (computed
        once per neighbourhood: a tick asks for it several times)."""
        return self.index >= 0

    @property
    def n_links(self) -> int:
        """Number of ordered (receiver, sender) pairs."""
        return int(self.count.sum())

    def of(self, i: int) -> np.ndarray:
        """The senders robot ``i`` hears, ascending: (count[i],) int."""
        return self.index[i, : self.count[i]]

    @cached_property
    def pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """The unordered pairs in the relation, ``(i, j)`` int arrays with i < j, ascending
        (``np.triu_indices`` order): i hears j, j hears i, or both, each pair once. Every
        pair closer than the smallest R_hi is one (the fault monitor's candidates)."""
        receiver, sender = self.links()
        key = np.minimum(receiver, sender) * self.n + np.maximum(receiver, sender)
        key.sort()  # a symmetric relation holds each pair twice: keep one
        key = key[np.concatenate(([True], key[1:] != key[:-1]))] if key.size else key
        return key // self.n, key % self.n

    def links(self) -> tuple[np.ndarray, np.ndarray]:
        """All ordered pairs as ``(receiver, sender)`` int arrays, receiver-major, ascending."""
        receiver, slot = np.nonzero(self.mask)
        return receiver, self.index[receiver, slot]

    def dense(self) -> np.ndarray:
        """(N, N) bool adjacency, ``[i, j]`` = "i hears j"; the diagonal is False."""
        adjacency = np.zeros((self.n, self.n), dtype=bool)
        receiver, sender = self.links()
        adjacency[receiver, sender] = True
        return adjacency

    @classmethod
    def from_links(cls, n: int, receiver: np.ndarray, sender: np.ndarray) -> Heard:
        """Build the padded layout from ordered pairs (any order, no duplicates)."""
        receiver = np.asarray(receiver, dtype=np.intp)
        sender = np.asarray(sender, dtype=np.intp)
        order = np.argsort(receiver * n + sender)  # = lexsort((sender, receiver)), 8x cheaper
        receiver, sender = receiver[order], sender[order]
        count = np.bincount(receiver, minlength=n).astype(np.intp)
        width = max(int(count.max(initial=0)), 1)
        start = np.concatenate(([0], np.cumsum(count)[:-1]))
        slot = np.arange(receiver.size) - start[receiver]
        index = np.full((n, width), -1, dtype=np.intp)
        index[receiver, slot] = sender
        return cls(index=index, count=count)


def _validated(positions: np.ndarray, R_hi: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    q = np.asarray(positions, dtype=float)
    if q.ndim != 2 or q.shape[1] != 2:
        raise ConfigError(f"sensing: positions must be an (N, 2) array, got shape {q.shape}")
    if not np.isfinite(q).all():
        bad = int(np.flatnonzero(~np.all(np.isfinite(q), axis=1))[0])
        raise ConfigError(f"sensing: position of robot {bad} is not finite: {q[bad].tolist()}")
    radius = np.asarray(R_hi, dtype=float)
    if radius.shape != (q.shape[0],):
        radius = np.broadcast_to(radius, (q.shape[0],))
    if not ((radius > 0.0) & (radius < np.inf)).all():  # nan and inf fail too
        bad = int(np.flatnonzero(~(np.isfinite(radius) & (radius > 0.0)))[0])
        raise ConfigError(f"sensing: R_hi of robot {bad} must be positive, got {radius[bad]}")
    return q, radius


def who_hears(positions: np.ndarray, R_hi: np.ndarray | float) -> Heard:
    """Assumption 1 of [Do2008]: i hears j (j != i) iff ``||q_i - q_j|| < R_hi_i``  [m].

    ``positions``: (N, 2) P0 of every robot [m]; ``R_hi``: (N,) or scalar sensing radius [m].
    The pairs in which either robot's disc holds the other (:func:`.pairs.close_pairs`),
    then each direction kept iff strictly inside the receiver's own disc.
    """
    q, radius = _validated(positions, R_hi)
    pairs = close_pairs(q, radius)
    a, b, d = pairs.i, pairs.j, pairs.distance
    index, count = pairs.directed_rows(d < radius[a], d < radius[b])
    heard = Heard(index=index, count=count)
    heard.__dict__["pairs"] = (a, b)  # primes the cached property: the same pairs, ascending
    return heard


def gather(heard: Heard, values: np.ndarray, fill: float = 0.0) -> np.ndarray:
    """Each receiver's copy of its senders' ``values`` (N, ...): (N, K, ...), ``fill`` on padding.

    Exchange 2 of derivation.md §6 in the vectorised layout: no noise, no delay.
    """
    values = np.asarray(values)
    out = np.full(heard.index.shape + values.shape[1:], fill, dtype=np.result_type(values, fill))
    mask = heard.mask
    out[mask] = values[heard.index[mask]]
    return out


def select(heard: Heard, items: Sequence[T]) -> list[list[T]]:
    """Each receiver's list of its senders' ``items``: the per-robot layout of :func:`gather`."""
    return [[items[j] for j in heard.of(i)] for i in range(heard.n)]
