"""What the testbed measures about a run at each recorded tick (it may know the truth).

The controller never sees any of this: the true parameters enter only here, to record
Theta and — when the controller is the paper's law, whose estimate theta_hat is its
``theta_hat`` series — to evaluate the Lyapunov function (44) of [Do2008].
"""

from __future__ import annotations

import numpy as np

from formation_ctrl.control import phi_II
from formation_ctrl.control.lyapunov import Gamma_inverse, TrackingErrors
from formation_ctrl.controllers.do2008 import TeamLaw
from formation_ctrl.params import DiffDriveParams
from formation_ctrl.plants.base import TeamState
from formation_ctrl.recording import TickSeries, team_gaps
from formation_ctrl.recording.gaps import close_gaps, covered_gaps, pair_index
from formation_ctrl.reference import ReferenceSample
from formation_ctrl.runner.controllers import TeamTick
from formation_ctrl.sensing import Heard
from formation_ctrl.sensing.pairs import close_pairs, largest_radius
from formation_ctrl.world import StaticWorld

_DENSE_GAPS_MAX = 100
"""Teams up to this size take the min gap of unrecorded ticks from the (N, N) distances
(:func:`team_gaps`, one compiled call) rather than a pair search (:func:`close_gaps`): the
same numbers, and cheaper up to ≈ 200 robots (N = 10: 7 vs 96 µs per call, N = 100: 54 vs
183 µs, N = 200: 202 vs 264 µs; kept at 100, where both are well apart)."""
_COVER_MARGIN = 1e-9
"""Relative margin taken off the smallest R_hi: the sensing relation compares
``hypot(dx, dy)``, the gaps ``sqrt(dx * dx + dy * dy)``, which may differ in the last bit."""


class Observer:
    """Builds the :class:`~formation_ctrl.recording.TickSeries` of a tick.

    ``law``: the paper's law of the run (its gains, dimensions, backend) when the
    controller is ``do2008``, for (44); None: no Lyapunov function (recorded as nan).
    ``columns``: the column names of the controller's series (``Controller.series_columns``).
    """

    def __init__(
        self,
        params: tuple[DiffDriveParams, ...],
        offsets: np.ndarray,
        R_lo: np.ndarray,
        law: TeamLaw | None,
        R_hi: np.ndarray | None = None,
        columns: dict[str, tuple[str, ...]] | None = None,
        world: StaticWorld | None = None,
    ) -> None:
        self.offsets = offsets
        self.world = world if world is not None and world.n_obstacles else None
        self.R_lo = R_lo
        self.columns = dict(columns or {})
        # Theta and Mbar are computed properties: once per distinct robot model, not N times
        models = {id(p): p for p in params}
        theta = {k: p.Theta for k, p in models.items()}
        m_bar = {k: p.M_bar for k, p in models.items()}
        self.theta_true = np.array([theta[id(p)] for p in params])
        self.M_bar = np.array([m_bar[id(p)] for p in params])
        self._pairs = pair_index(R_lo)
        self._law = law
        if law is not None:
            self._Gamma_inv = Gamma_inverse(law.gains, len(offsets))  # constant: once per run
            self._b_max = largest_radius(law.gains.b_ij, len(offsets))
        # every pair closer than this is in the sensing relation (Assumption 1)
        self._covered = None if R_hi is None else float(np.min(R_hi)) * (1.0 - _COVER_MARGIN)

    def phi_II(
        self,
        state: TeamState,
        theta_hat: np.ndarray,
        ref: ReferenceSample,
        tracking: TrackingErrors | None = None,
    ) -> float:
        """Eq. (44) at the true state, with the true Theta and Mbar (nan if not finite).

        The law's neighbours and the sum of beta_ij are the pairs closer than b_ij
        (:func:`~formation_ctrl.sensing.pairs.close_pairs`, O(N log N)): the law's
        default relation, and every pair with a nonzero beta_ij (property 3 of eq. 21).
        ``tracking``: the law's errors on that relation at this state, if the caller has
        them (the compiled ticks), else the law is evaluated here."""
        law = self._law
        with np.errstate(all="ignore"):
            pairs = close_pairs(state.pose[:, :2], law.gains.b_ij, self._b_max)
            out = tracking
            if out is None:
                idx, mask = pairs.rows()
                out = law.evaluate(state.pose, state.vel, theta_hat, self.offsets, ref, idx, mask)
            value = phi_II(
                state.pose,
                state.vel,
                theta_hat,
                self.offsets,
                ref,
                out,
                law.gains,
                self.theta_true,
                self.M_bar,
                (pairs.i, pairs.j),
                self._Gamma_inv,
            )
        return value if np.isfinite(value) else float("nan")

    def series(
        self,
        state: TeamState,
        tick: TeamTick,
        ref: ReferenceSample,
        contacts: int,
        with_lyapunov: bool,
        gap_all: bool = True,
        in_range: Heard | None = None,
        obstacle_contacts: int = 0,
        safety: dict[str, np.ndarray] | None = None,
        tracking: TrackingErrors | None = None,
    ) -> TickSeries:
        """The tick's series; ``with_lyapunov`` evaluates (44) and ``gap_all`` Gap_all
        (Fig. 4e), otherwise nan: both are recorded at samples only, so a caller that knows
        the tick will not be recorded skips them (Gap_all's N(N-1)/2 logarithms). Every
        tick carries the min gap and the violations the window series need. Above
        ``_DENSE_GAPS_MAX`` robots ``distances`` is never the (N, N) but a
        :class:`~formation_ctrl.recording.gaps.ClosePairs`: of every pair with ``gap_all``
        (or non-finite positions), else (finite positions) of the close pairs only (a
        pair search, O(N log N)). ``in_range``: the tick's sensing relation at these positions (an
        Observer built with ``R_hi``), whose pairs then serve as those close pairs when
        they hold the min gap (:func:`~formation_ctrl.recording.gaps.covered_gaps`), so
        that no second search is made: the same numbers. With a world of obstacles
        every tick carries the team's smallest obstacle clearance (the distance from a
        safety disc to the nearest obstacle, :meth:`StaticWorld.clearance`) and
        ``obstacle_contacts``, the plant's touching [robot, obstacle] pairs. ``safety``:
        the safety filter's series of the tick (:mod:`formation_ctrl.runner.safety`);
        ``tracking``: for (44), see :meth:`phi_II`."""
        q = state.pose[:, :2]
        q_d = ref.q_od + self.offsets
        small = q.shape[0] <= _DENSE_GAPS_MAX
        if gap_all or small or not np.all(np.isfinite(q)):
            gaps = team_gaps(q, self.R_lo, self._pairs, with_product=gap_all, dense=small)
        else:
            gaps = None
            if in_range is not None:
                if self._covered is None:
                    raise ValueError("Observer.series: in_range needs an Observer with R_hi")
                gaps = covered_gaps(q, self.R_lo, *in_range.pairs, self._covered)
            if gaps is None:
                gaps = close_gaps(q, self.R_lo)
        slip = np.hypot(state.vel[:, 0] - state.body_vel[:, 0], state.body_vel[:, 1])
        clearance = (
            float("nan")
            if self.world is None
            else float(np.min(self.world.clearance(q, self.R_lo)))
        )
        lyap = (
            self.phi_II(state, tick.series["theta_hat"], ref, tracking)
            if (self._law is not None and with_lyapunov)
            else float("nan")
        )
        return TickSeries(
            pose=state.pose,
            vel=state.vel,
            tau=tick.tau,
            tau_requested=tick.tau_requested,
            ref_q_od=np.asarray(ref.q_od, dtype=float),
            ref_phi_od=float(ref.phi_od),
            q_d=q_d,
            position_error=q - q_d,
            heading_error=state.pose[:, 2] - ref.phi_od,
            distances=gaps.distances,
            min_gap=gaps.min_gap,
            log10_gap_all=gaps.log10_gap_all,
            negative_gaps=gaps.negative_gaps,
            lyapunov=lyap,
            saturated=tick.saturated,
            slip=slip,
            safety_violations=gaps.negative_gaps,
            contacts=contacts,
            theta_true=self.theta_true,
            min_gap_pair=gaps.min_gap_pair,
            controller=tick.series,
            controller_columns=self.columns,
            obstacle_clearance=clearance,
            obstacle_contacts=obstacle_contacts,
            safety=dict(safety or {}),
        )
