"""The state broadcasts through an imperfect channel: noise, delay and message loss on top
of who hears whom (:class:`~formation_ctrl.sensing.heard.Heard`).

Exchange 1 of derivation.md §6 as the receivers get it; the defaults are exact.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from formation_ctrl.errors import ConfigError, FormationCtrlError
from formation_ctrl.sensing.heard import Heard, gather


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

    heard: Heard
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
        in_range: Heard,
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
            heard = Heard.from_links(in_range.n, receiver[kept], sender[kept])
        rx_pose = gather(heard, sent_pose)
        if opts.position_noise_sigma > 0.0 or opts.heading_noise_sigma > 0.0:
            rng = np.random.default_rng((opts.seed, tick, _NOISE_STREAM))
            sigma = np.array([opts.position_noise_sigma] * 2 + [opts.heading_noise_sigma])
            mask = heard.mask
            rx_pose[mask] += rng.standard_normal((heard.n_links, 3)) * sigma
        return HeardStates(heard, rx_pose, gather(heard, sent_vel), gather(heard, sent_offset))
