"""Who hears whom: the sensing/communication disc of [Do2008], Assumption 1.

Robot i hears robot j (j != i) iff P0 of j lies strictly inside i's disc:
``||q_i - q_j|| < R_hi_i`` (section 0 of equations.md). With different radii the relation
is asymmetric. The distance is ``numpy.hypot(dx, dy)``, the same in every path, so that
the KD-tree search and a brute-force check agree to the last bit, boundary included.

The search uses :class:`scipy.spatial.cKDTree` with ``r = max R_hi``, so that a spread
team of N robots with a handful of neighbours each costs O(N log N) to build and O(N)
pairs to filter, never the O(N^2) of a dense distance matrix.

Two layouts of the same relation (:class:`Neighbourhood`):
- ``index`` (N, K) int, the neighbours of receiver i in ascending order in
  ``index[i, :count[i]]``, padded with -1 (K = the largest count, at least 1), and
  ``count`` (N,): for vectorised code and for building per-robot message lists;
- ``dense()`` (N, N) bool, ``dense()[i, j]`` = "i hears j": for small teams.

Noise, delay and message loss on top of this relation: :class:`SensingOptions` and
:class:`Channel`.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TypeVar

import numpy as np
from scipy.spatial import cKDTree

from formation_ctrl.errors import ConfigError, FormationCtrlError
from formation_ctrl.sensing_cells import cell_pairs

T = TypeVar("T")

_SEARCH_MARGIN = 1e-9
"""Relative margin on the KD-tree radius: pairs the tree's own rounding might drop at
``r = max R_hi`` are kept, then decided exactly by ``hypot(dx, dy) < R_hi_i``."""
_DENSE_MAX = 48
"""Teams up to this size use the dense distances instead of a KD-tree (the same relation;
measured crossover ≈ 50 robots)."""


@dataclass(frozen=True)
class Neighbourhood:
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
    def from_links(cls, n: int, receiver: np.ndarray, sender: np.ndarray) -> Neighbourhood:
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

    @classmethod
    def from_sorted_links(cls, n: int, receiver: np.ndarray, sender: np.ndarray) -> Neighbourhood:
        """:meth:`from_links` for pairs already receiver-major, ascending (as ``np.nonzero``
        of an adjacency gives them): no sort."""
        count = np.bincount(receiver, minlength=n)
        index = np.full((n, max(int(count.max(initial=0)), 1)), -1, dtype=np.intp)
        start = np.cumsum(count) - count
        index[receiver, np.arange(receiver.size) - start[receiver]] = sender
        return cls(index=index, count=count.astype(np.intp))

    @classmethod
    def from_dense(cls, adjacency: np.ndarray) -> Neighbourhood:
        """Build the padded layout from an (N, N) bool adjacency (diagonal ignored)."""
        adjacency = np.array(adjacency, dtype=bool)
        np.fill_diagonal(adjacency, False)
        receiver, sender = np.nonzero(adjacency)
        return cls.from_links(adjacency.shape[0], receiver, sender)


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


def neighbours(positions: np.ndarray, R_hi: np.ndarray | float) -> Neighbourhood:
    """Assumption 1 of [Do2008]: i hears j (j != i) iff ``||q_i - q_j|| < R_hi_i``  [m].

    ``positions``: (N, 2) P0 of every robot [m]; ``R_hi``: (N,) or scalar sensing radius [m].
    Candidate pairs within ``r = max R_hi`` (a grid of cells, :mod:`sensing_cells`, or a
    KD-tree for a sparse team), then each ordered pair is kept iff strictly inside the
    receiver's own disc.
    """
    q, radius = _validated(positions, R_hi)
    n = q.shape[0]
    if n < 2:
        return Neighbourhood.from_links(n, np.zeros(0, np.intp), np.zeros(0, np.intp))
    if n <= _DENSE_MAX:
        return _neighbours_dense(q, radius)
    r_search = float(radius.max()) * (1.0 + _SEARCH_MARGIN)
    candidates = cell_pairs(q, r_search)
    if candidates is None:  # too sparse for a grid of cells
        # a sliding-midpoint tree, not median-balanced: the same pairs (query_pairs tests
        # every candidate's distance), ≈ 1.5x cheaper to build and search at N = 1000
        tree = cKDTree(q, balanced_tree=False, compact_nodes=False)
        pairs = tree.query_pairs(r_search, output_type="ndarray")
        candidates = pairs[:, 0], pairs[:, 1]
    a, b = candidates
    d = np.hypot(q[b, 0] - q[a, 0], q[b, 1] - q[a, 1])
    a_hears_b = d < radius[a]
    b_hears_a = d < radius[b]
    receiver = np.concatenate((a[a_hears_b], b[b_hears_a]))
    sender = np.concatenate((b[a_hears_b], a[b_hears_a]))
    heard = Neighbourhood.from_links(n, receiver, sender)
    kept = a_hears_b | b_hears_a  # the candidates have a < b: sort them, no dedup
    i, j = a[kept], b[kept]
    order = np.argsort(i * n + j)
    heard.__dict__["pairs"] = (i[order], j[order])  # primes the cached property
    return heard


def _neighbours_dense(q: np.ndarray, radius: np.ndarray) -> Neighbourhood:
    """The relation of :func:`neighbours` from the (N, N) distances, for small teams where
    building a tree costs more (N = 10: ≈ 2x cheaper, measured). Distances are formed as in
    the tree path, ``hypot`` of the coordinate differences (symmetric to the bit)."""
    d = np.hypot(q[None, :, 0] - q[:, None, 0], q[None, :, 1] - q[:, None, 1])
    adjacency = d < radius[:, None]
    np.fill_diagonal(adjacency, False)
    receiver, sender = np.nonzero(adjacency)
    return Neighbourhood.from_sorted_links(q.shape[0], receiver, sender)


def neighbours_brute_force(positions: np.ndarray, R_hi: np.ndarray | float) -> Neighbourhood:
    """The same relation as :func:`neighbours` by the dense O(N^2) distance matrix.

    The reference for tests and for teams so small that the tree does not pay.
    """
    q, radius = _validated(positions, R_hi)
    d = np.hypot(q[None, :, 0] - q[:, None, 0], q[None, :, 1] - q[:, None, 1])
    return Neighbourhood.from_dense(d < radius[:, None])


def gather(heard: Neighbourhood, values: np.ndarray, fill: float = 0.0) -> np.ndarray:
    """Each receiver's copy of its senders' ``values`` (N, ...): (N, K, ...), ``fill`` on padding.

    Exchange 2 of equations.md section 6 in the vectorised layout: no noise, no delay.
    """
    values = np.asarray(values)
    out = np.full(heard.index.shape + values.shape[1:], fill, dtype=np.result_type(values, fill))
    mask = heard.mask
    out[mask] = values[heard.index[mask]]
    return out


def select(heard: Neighbourhood, items: Sequence[T]) -> list[list[T]]:
    """Each receiver's list of its senders' ``items``: the per-robot layout of :func:`gather`."""
    return [[items[j] for j in heard.of(i)] for i in range(heard.n)]


@dataclass(frozen=True)
class SensingOptions:
    """Imperfections of exchange 1 (the state broadcasts); the defaults are exact.

    - ``position_noise_sigma`` [m]: standard deviation of the zero-mean Gaussian noise
      added to each received coordinate x, y of a sender's P0 (independent per axis);
    - ``heading_noise_sigma`` [rad]: the same on the received heading phi;
    - ``delay_ticks``: a receiver hears the broadcast its sender made that many control
      ticks ago (who hears whom is still decided by the current positions); during the
      first ``delay_ticks`` ticks of a run it hears the first broadcast;
    - ``loss_probability``: each (tick, receiver, sender) message is lost independently
      with this probability; a lost message means the receiver does not hear that
      sender at that tick, in either exchange, so the law treats j as absent
      (outside i's disc) for that tick;
    - ``seed``: the noise and the losses of tick t come from generators seeded with
      ``(seed, t)``, so a run is reproducible and independent of how controllers run.
    """

    position_noise_sigma: float = 0.0
    heading_noise_sigma: float = 0.0
    delay_ticks: int = 0
    loss_probability: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("position_noise_sigma", "heading_noise_sigma"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ConfigError(f"sensing.{name}: must be a finite number >= 0, got {value}")
        if not (isinstance(self.delay_ticks, int | np.integer) and self.delay_ticks >= 0):
            raise ConfigError(
                f"sensing.delay_ticks: must be an integer >= 0, got {self.delay_ticks}"
            )
        if not (0.0 <= self.loss_probability < 1.0):
            raise ConfigError(
                f"sensing.loss_probability: must be in [0, 1), got {self.loss_probability}"
            )
        if not (isinstance(self.seed, int | np.integer) and self.seed >= 0):
            raise ConfigError(f"sensing.seed: must be an integer >= 0, got {self.seed}")

    @property
    def exact(self) -> bool:
        """True when the channel passes every message through unchanged."""
        return (
            self.position_noise_sigma == 0.0
            and self.heading_noise_sigma == 0.0
            and self.delay_ticks == 0
            and self.loss_probability == 0.0
        )


@dataclass(frozen=True)
class HeardStates:
    """Exchange 1 as received, in the padded layout of ``heard`` (0 on padding: mask it).

    ``heard``: who heard whom after message loss; ``pose`` (N, K, 3), ``vel`` (N, K, 2),
    ``offset`` (N, K, 2): receiver i's copy of the k-th sender's broadcast.
    """

    heard: Neighbourhood
    pose: np.ndarray
    vel: np.ndarray
    offset: np.ndarray

    def rows(self, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Receiver ``i``'s senders and their received pose, vel, offset (unpadded)."""
        c = self.heard.count[i]
        return self.heard.index[i, :c], self.pose[i, :c], self.vel[i, :c], self.offset[i, :c]


_LOSS_STREAM = 0
_NOISE_STREAM = 1


class Channel:
    """The state broadcasts of one run, tick by tick, through :class:`SensingOptions`.

    The runner calls :meth:`transmit` once per control tick, with consecutive ticks, and
    hands the result to the controllers however they run; the controllers only receive.
    Random draws for tick t come from ``numpy.random.default_rng((seed, t, stream))``,
    consumed in receiver-major, ascending-sender order, so they depend only on the seed,
    the tick and who is in range.
    """

    def __init__(self, options: SensingOptions | None = None) -> None:
        self.options = options if options is not None else SensingOptions()
        self._history: deque[tuple[np.ndarray, np.ndarray, np.ndarray]] = deque(
            maxlen=self.options.delay_ticks + 1
        )
        self._last_tick: int | None = None

    def carried(self, ticks: int) -> None:
        """The next ``ticks`` ticks were carried exactly elsewhere (the compiled ticks of
        :mod:`formation_ctrl.runner.fast_loop`): only for an exact channel, which keeps no
        history."""
        if not self.options.exact:
            raise FormationCtrlError("sensing channel: only an exact channel carries ticks")
        if self._last_tick is not None:
            self._last_tick += ticks

    def transmit(
        self,
        tick: int,
        in_range: Neighbourhood,
        pose: np.ndarray,
        vel: np.ndarray,
        offset: np.ndarray,
    ) -> HeardStates:
        """What each receiver hears at ``tick`` of the broadcasts ``pose`` (N, 3) [m, m, rad],
        ``vel`` (N, 2) [m/s, rad/s], ``offset`` (N, 2) [m] of robots ``in_range``."""
        if self._last_tick is not None and tick != self._last_tick + 1:
            raise FormationCtrlError(
                f"sensing channel: tick {tick} follows tick {self._last_tick}; "
                "ticks must be consecutive"
            )
        self._last_tick = tick
        opts = self.options
        if opts.exact:  # one gather of the packed broadcasts: the same values, a third the calls
            packed = gather(in_range, np.concatenate((pose, vel, offset), axis=1, dtype=float))
            return HeardStates(in_range, packed[..., 0:3], packed[..., 3:5], packed[..., 5:7])
        self._history.append((np.array(pose, float), np.array(vel, float), np.array(offset, float)))
        sent_pose, sent_vel, sent_offset = self._history[0]
        heard = in_range
        if opts.loss_probability > 0.0:
            receiver, sender = in_range.links()
            rng = np.random.default_rng((opts.seed, tick, _LOSS_STREAM))
            kept = rng.random(receiver.size) >= opts.loss_probability
            heard = Neighbourhood.from_links(in_range.n, receiver[kept], sender[kept])
        rx_pose = gather(heard, sent_pose)
        if opts.position_noise_sigma > 0.0 or opts.heading_noise_sigma > 0.0:
            rng = np.random.default_rng((opts.seed, tick, _NOISE_STREAM))
            sigma = np.array([opts.position_noise_sigma] * 2 + [opts.heading_noise_sigma])
            mask = heard.mask
            rx_pose[mask] += rng.standard_normal((heard.n_links, 3)) * sigma
        return HeardStates(heard, rx_pose, gather(heard, sent_vel), gather(heard, sent_offset))
