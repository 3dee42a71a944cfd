"""The events of a run and what the scenario's ``faults`` policy does on each.

Every check runs at the control tick the event happens. A fault whose policy is ``stop``
raises :class:`StopRunError`, which ends the run at that tick; one whose policy is ``record``
is logged as an event of the recording when it *starts* — a pair of robots entering a
safety-disc violation or a contact, a MuJoCo warning not raised in the previous period —
and counted, and the run goes on. A pair that stays in violation for many ticks is one
episode and one event; it counts again when it leaves and re-enters.

Events and their policy key (``faults.<key>``, defaults in brackets): a non-finite state
or torque ``nan`` [stop only], a MuJoCo warning ``instability`` [stop; a warning on which
MuJoCo resets its data, e.g. a non-finite acceleration, always stops], a safety-disc
violation ``safety_violation`` [record], a robot–robot contact ``contact`` [record], a
robot–obstacle contact ``obstacle_contact`` [record; counted only in a world with
obstacles], a controller process that died or hung ``process_death`` [stop only], SIGINT / SIGTERM
``signal`` [stop only]; with a ``safety_filter``, a robot whose filter QP became
infeasible ``filter_infeasible`` [record only; counted only with a filter].
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from formation_ctrl.recording import Recorder
from formation_ctrl.recording.gaps import ClosePairs
from formation_ctrl.scenario.schema import Faults


class StopRunError(Exception):
    """Ends a run at simulated time ``t`` [s] after ``ticks`` control ticks; ``status``
    is ``stopped`` or ``interrupted`` and ``reason`` one line."""

    def __init__(self, status: str, reason: str, t: float, ticks: int) -> None:
        super().__init__(reason)
        self.status = status
        self.reason = reason
        self.t = t
        self.ticks = ticks


def violating_pairs(distances: np.ndarray | ClosePairs, R_lo: np.ndarray) -> set[tuple[int, int]]:
    """Pairs i < j whose safety discs overlap, ||q_ij|| < R_lo_i + R_lo_j (eq. 7 broken),
    from the (N, N) distances or the :class:`ClosePairs` (which hold every such pair)."""
    if isinstance(distances, ClosePairs):
        bad = distances.distances < R_lo[distances.i] + R_lo[distances.j]
        i, j = distances.i[bad], distances.j[bad]
    else:
        i, j = np.nonzero(np.triu(distances < R_lo[:, None] + R_lo[None, :], k=1))
    return set(zip(i.tolist(), j.tolist(), strict=True))


class FaultMonitor:
    """Applies ``faults`` to the events of one run and logs them to ``rec``.

    ``counts`` holds, per policy key, how many episodes started (for ``instability``: how
    many distinct warnings were raised).
    """

    def __init__(
        self,
        faults: Faults,
        rec: Recorder,
        names: Sequence[str],
        obstacle_names: Sequence[str] = (),
        filtered: bool = False,
    ) -> None:
        self.faults = faults
        self.rec = rec
        self.names = tuple(names)
        self.obstacle_names = tuple(obstacle_names)
        self.counts = {"safety_violation": 0, "contact": 0, "instability": 0}
        if self.obstacle_names:
            self.counts["obstacle_contact"] = 0
        if filtered:
            self.counts["filter_infeasible"] = 0
        self._active: dict[str, set] = {key: set() for key in self.counts}

    @property
    def quiet(self) -> bool:
        """No episode is going on (no pair in violation or contact, no warning of the
        last period, no infeasible filter): a tick without a new event logs nothing."""
        return not any(self._active.values())

    def _pair(self, pair: tuple[int, int]) -> str:
        return f"{self.names[pair[0]]} - {self.names[pair[1]]}"

    def _bad(self, *arrays: np.ndarray) -> str:
        n = len(self.names)
        bad = np.zeros(n, dtype=bool)
        for a in arrays:
            bad |= ~np.all(np.isfinite(np.asarray(a, dtype=float).reshape(n, -1)), axis=1)
        names = [self.names[i] for i in np.flatnonzero(bad)]
        more = f" and {len(names) - 5} more" if len(names) > 5 else ""
        return ", ".join(names[:5]) + more

    def signal(self, flag: Sequence[str], t: float, tick: int) -> None:
        """A SIGINT / SIGTERM received since the last tick ends the run (``interrupted``)."""
        if flag:
            raise StopRunError("interrupted", f"received {flag[0]}", t, tick)

    def state(self, pose: np.ndarray, vel: np.ndarray, t: float, tick: int) -> None:
        """A non-finite pose or velocity stops the run, naming the robots."""
        if not (np.isfinite(pose).all() and np.isfinite(vel).all()):
            raise StopRunError(
                "stopped", f"non-finite state at t = {t:.6g} s ({self._bad(pose, vel)})", t, tick
            )

    def torque(self, tau: np.ndarray, t: float, tick: int, kind: str) -> None:
        """A non-finite torque stops the run, naming the robots and the controller kind."""
        if not np.isfinite(tau).all():
            raise StopRunError(
                "stopped",
                f"non-finite torque at t = {t:.6g} s ({self._bad(tau)}; controller {kind})",
                t,
                tick,
            )

    def episodes(
        self, key: str, current: set, t: float, tick: int, what: str, detail: str = ""
    ) -> None:
        """The episodes of fault ``key`` at this tick: ``current`` the set of its instances
        now (pairs, warnings); each instance not in the previous tick's set starts an
        episode, counted and handled by the scenario's policy for ``key``."""
        started = sorted(current - self._active[key])
        self._active[key] = current
        if not started:
            return
        self.counts[key] += len(started)
        shown = ", ".join(self._pair(p) if isinstance(p, tuple) else str(p) for p in started[:5])
        more = f" and {len(started) - 5} more" if len(started) > 5 else ""
        text = f"{what} {shown}{more}{detail} at t = {t:.6g} s"
        self.rec.log_event(t, "warning", text)
        if getattr(self.faults, key) == "stop":
            raise StopRunError("stopped", text, t, tick)

    def gaps(
        self,
        distances: np.ndarray | ClosePairs,
        R_lo: np.ndarray,
        min_gap: float,
        t: float,
        tick: int,
    ) -> None:
        """Pairs whose safety discs start to overlap (eq. 7 broken). ``min_gap`` >= 0 (no
        pair overlaps: a gap is negative iff ``||q_ij|| < R_lo_i + R_lo_j``) with none in
        violation before is the common tick: nothing to search."""
        if min_gap >= 0.0 and not self._active["safety_violation"]:
            return
        self.episodes(
            "safety_violation",
            violating_pairs(distances, R_lo),
            t,
            tick,
            "safety-disc violation",
            f" (min gap {min_gap:.4g} m)",
        )

    def contacts(self, pairs: np.ndarray, t: float, tick: int) -> None:
        """Pairs of robots whose bodies start to touch (MuJoCo contacts, (K, 2) indices)."""
        if len(pairs) == 0 and not self._active["contact"]:
            return
        current = {(int(min(i, j)), int(max(i, j))) for i, j in np.asarray(pairs).reshape(-1, 2)}
        self.episodes("contact", current, t, tick, "robot-robot contact")

    def obstacle_contacts(self, pairs: np.ndarray, t: float, tick: int) -> None:
        """Robots whose bodies start to touch an obstacle ((K, 2) [robot, obstacle id])."""
        if len(pairs) == 0 and not self._active["obstacle_contact"]:
            return
        current = {
            f"{self.names[i]} - {self.obstacle_names[k]}"
            for i, k in np.asarray(pairs).reshape(-1, 2).tolist()
        }
        self.episodes("obstacle_contact", current, t, tick, "robot-obstacle contact")

    def filter_infeasible(
        self,
        infeasible: np.ndarray,
        t: float,
        tick: int,
        applied: str = "the least-violating torque inside the torque box",
    ) -> None:
        """Robots whose safety-filter QP starts to be infeasible ((N,) bool): the event
        ``filter_infeasible`` names them and what they ``applied`` instead: the
        least-violating command (the barrier rows relaxed by penalised slacks, the torque
        box kept; docs/safety.md). Recorded, never a stop: the run goes on with it."""
        current = set(np.flatnonzero(infeasible).tolist())
        started = sorted(current - self._active["filter_infeasible"])
        self._active["filter_infeasible"] = current
        if not started:
            return
        self.counts["filter_infeasible"] += len(started)
        shown = ", ".join(self.names[i] for i in started[:5])
        more = f" and {len(started) - 5} more" if len(started) > 5 else ""
        self.rec.log_event(
            t, "filter_infeasible", f"{shown}{more} at t = {t:.6g} s: applied {applied}"
        )

    def warnings(self, warnings: Sequence[str], t: float, tick: int, reset: bool) -> None:
        """MuJoCo warnings raised in the period that ended at ``t``. ``reset``: MuJoCo
        reset its data in that period (as it does on a non-finite acceleration), so the
        run cannot go on whatever ``faults.instability`` says."""
        if reset:
            shown = ", ".join(warnings) or "no warning"
            text = f"MuJoCo reset the simulation ({shown}) at t = {t:.6g} s"
            self.rec.log_event(t, "warning", text)
            self.counts["instability"] += 1
            raise StopRunError("stopped", text, t, tick)
        if warnings or self._active["instability"]:
            self.episodes("instability", set(warnings), t, tick, "MuJoCo warning")

    def summary(self) -> str:
        """One line: the episodes counted, e.g. ``safety_violation 2, contact 0, …``."""
        return ", ".join(f"{key} {count}" for key, count in self.counts.items())
