"""The compiled stages of [Do2008] called from Python: :class:`Workspace` and the fresh
:func:`stage_one` / :func:`stage_two`, with the numpy stages' signatures.

A workspace holds the records of :mod:`.records` and the output records for M robots with
K neighbour slots, allocated once: a caller that evaluates the law every tick (the do2008
controller) keeps one per K, so that a call copies its inputs into place and runs one
compiled loop (:func:`.stages.stage_one_rows`, :func:`.stages.stage_two_rows`).

After its first call a workspace calls the compiled function of its records' types
directly (numba's ``Dispatcher.get_overload``): the records are its own arrays, of types
fixed when they are built, so numba's typing of ≈ 50 arrays in named tuples at every call
(≈ 3.5 µs of Stage I's ≈ 5.7 µs and ≈ 5 µs of Stage II's ≈ 8.5 µs at N = 10,
docs/performance.md) is done once.
"""

from __future__ import annotations

import operator

import numba
import numpy as np

from formation_ctrl.control.bump import PolynomialBump
from formation_ctrl.control.compiled.records import (
    REF_SIZE,
    StageOneConstants,
    StageTwoConstants,
    TickInputs,
    ref_vector,
    stage_one_constants,
)
from formation_ctrl.control.compiled.stages import stage_one_rows, stage_two_rows, supports
from formation_ctrl.control.neighbours import PaddedNeighbours
from formation_ctrl.control.psi import Psi
from formation_ctrl.control.stage_one import PairTerms, StageOne
from formation_ctrl.control.stage_two import StageOneHeard, StageTwo
from formation_ctrl.errors import ConfigError
from formation_ctrl.reference import ReferenceSample


def stage_one(
    pose: np.ndarray,
    vel: np.ndarray,
    offset: np.ndarray,
    nb: PaddedNeighbours,
    ref: ReferenceSample,
    k0: float,
    psi: Psi,
    bump: PolynomialBump,
) -> StageOne:
    """Stage I of [Do2008], eq. (15)-(30) and the first line of (42), compiled.

    Arguments and result as :func:`.stage_one.stage_one` (M robots, padded neighbours);
    ``psi`` arctan or tanh, ``bump`` polynomial (:func:`.stages.supports`). Fresh arrays:
    a :class:`Workspace` of its own.
    """
    return Workspace(*np.shape(nb.mask)).stage_one(pose, vel, offset, nb, ref, k0, psi, bump)


def stage_two(
    s1: StageOne,
    vel: np.ndarray,
    nb: PaddedNeighbours,
    heard: StageOneHeard,
    theta_hat: np.ndarray,
    ref: ReferenceSample,
    k0: float,
    k: np.ndarray,
    L: np.ndarray,
    Gamma: np.ndarray,
    r: np.ndarray,
    b: np.ndarray,
) -> StageTwo:
    """Eq. (38), (42), (43) and (46) of [Do2008] for M robots, compiled.

    Arguments and result as :func:`.stage_two.stage_two`: ``s1`` this tick's Stage I (from
    either implementation), ``nb`` exchange 1 and ``heard`` exchange 2 in the padded layout.
    Fresh arrays: a :class:`Workspace` of its own.
    """
    return Workspace(*np.shape(nb.mask)).stage_two(
        s1, vel, nb, heard, theta_hat, ref, k0, k, L, Gamma, r, b
    )


def empty_stage_one(M: int, K: int) -> StageOne:
    """A Stage-I record of uninitialised arrays for M robots and K slots (the output
    :func:`.stages.stage_one_rows` writes)."""
    e = np.empty
    pairs = PairTerms(q_ij=e((M, K, 2)), beta1=e((M, K)), beta2=e((M, K)), beta3=e((M, K)))
    v2 = [e((M, 2)) for _ in range(10)]
    s = [e(M) for _ in range(6)]
    return StageOne(
        pairs=pairs,
        Omega=v2[0],
        Psi=v2[1],
        Psi1=v2[2],
        Psi2=v2[3],
        u=v2[4],
        u_sq=s[0],
        alpha_phi=s[1],
        alpha_v=s[2],
        phi_ie=s[3],
        heading=v2[5],
        heading_j=e((M, K, 2)),
        vartheta_ij=e((M, K, 2)),
        Omega_dot=v2[6],
        u_dot=v2[7],
        alpha_phi_dot=s[4],
        alpha_v_dot=s[5],
        g=v2[8],
        c=v2[9],
    )


def empty_stage_two(M: int, n_theta: int) -> StageTwo:
    """A Stage-II record of uninitialised arrays for M robots and ``n_theta`` estimates
    (the output :func:`.stages.stage_two_rows` writes)."""
    e = np.empty
    return StageTwo(
        alpha_w=e(M),
        alpha_w_dot=e(M),
        phi_ie_dot=e(M),
        D_nu_alpha_phi=e(M),
        varpi_ie=e((M, 2)),
        regressor=e((M, 2, n_theta)),
        sigma=e((M, 2)),
        tau=e((M, 2)),
        theta_hat_dot=e((M, n_theta)),
    )


def _resolved(dispatcher, *records: tuple):
    """``dispatcher(*records)``, then its compiled function for the records' types (to be
    called in its place while they keep those types)."""
    dispatcher(*records)
    return dispatcher.get_overload(tuple(numba.typeof(r) for r in records))


def _copy_into(dst: tuple, src: tuple) -> None:
    """Every array of the record ``src`` into the same field of ``dst`` (nested records
    field by field)."""
    for d, s in zip(dst, src, strict=True):
        if isinstance(d, tuple):
            _copy_into(d, s)
        else:
            np.copyto(d, s, casting="unsafe")


class Workspace:
    """The records of the compiled stages for M robots with K neighbour slots, allocated
    once. :meth:`stage_one` and :meth:`stage_two` take and return what :func:`stage_one`
    and :func:`stage_two` do; the returned records are this workspace's, overwritten by
    its next call (copy what you keep).

    Copied in only when another object is passed than last time: the offsets and the pair
    constants ``nb.a, nb.b``, ``k0``, psi and the bump (Stage I), the gains ``k0, k, L,
    Gamma, r, b`` (Stage II); Stage II reuses Stage I's reference vector for the same
    sample, and its ``vel`` and ``nb.mask`` for the same ``vel`` and ``nb`` after this
    workspace's own Stage I: change none of them in place between calls.

    ``tick``, ``one`` (after the first Stage I: ``one_constants``), ``heard``,
    ``theta_hat``, ``two`` and ``two_constants`` (after the first Stage II) are the
    records the compiled entries take (:mod:`.records`).
    """

    def __init__(self, M: int, K: int) -> None:
        self.M, self.K = M, K
        e = np.empty
        self.tick = TickInputs(
            pose=e((M, 3)),
            vel=e((M, 2)),
            offset=e((M, 2)),
            mask=np.zeros((M, K), np.bool_),
            q_j=e((M, K, 2)),
            phi_j=e((M, K)),
            v_j=e((M, K)),
            w_j=e((M, K)),
            a_ij=e((M, K)),
            b_ij=e((M, K)),
            ref=e(REF_SIZE),
        )
        self.one = empty_stage_one(M, K)
        self.heard = StageOneHeard(alpha_v=e((M, K)), alpha_v_dot=e((M, K)), c=e((M, K, 2)))
        self.theta_hat = e((M, 0))
        self.two = empty_stage_two(M, 0)
        self.one_constants: StageOneConstants | None = None
        self.two_constants: StageTwoConstants | None = None
        self._one_constants_of: tuple[object, ...] = (None, None, None)  # k0, psi, bump
        self._two_constants_of: tuple[object, ...] = ()  # what two_constants holds copies of
        self._one_rows = None  # stage_one_rows for these records' types, once resolved
        self._two_rows = None  # stage_two_rows likewise
        self._ref: ReferenceSample | None = None  # whose vector tick.ref holds
        self._inputs_of: tuple[object, ...] = ()  # the offset, a, b self holds copies of
        self._one_of: tuple[object, ...] = (None, None)  # vel, nb of the last Stage I

    def stage_one(
        self,
        pose: np.ndarray,
        vel: np.ndarray,
        offset: np.ndarray,
        nb: PaddedNeighbours,
        ref: ReferenceSample,
        k0: float,
        psi: Psi,
        bump: PolynomialBump,
    ) -> StageOne:
        """As :func:`stage_one`, into this workspace."""
        k0_of, psi_of, bump_of = self._one_constants_of
        if k0 is not k0_of or psi is not psi_of or bump is not bump_of:
            if not supports(psi, bump):
                raise ConfigError(
                    f"compiled stages: implement the polynomial bump and psi arctan/tanh, "
                    f"not {bump!r} with psi {psi.name!r}"
                )
            self.one_constants = stage_one_constants(k0, psi, bump)
            self._one_constants_of = (k0, psi, bump)
            self._one_rows = None
        t = self.tick
        ins = [
            (t.pose, pose),
            (t.vel, vel),
            (t.mask, nb.mask),
            (t.q_j, nb.q),
            (t.phi_j, nb.phi),
            (t.v_j, nb.v),
        ]
        of = self._inputs_of
        if not of or offset is not of[0] or nb.a is not of[1] or nb.b is not of[2]:
            ins += [(t.offset, offset), (t.a_ij, nb.a), (t.b_ij, nb.b)]
            self._inputs_of = (offset, nb.a, nb.b)
        for dst, src in ins:
            np.copyto(dst, src, casting="unsafe")
        self._one_of = (vel, nb)  # Stage II of the same tick finds them in place
        ref_vector(ref, t.ref)
        self._ref = ref  # Stage II of the same tick reuses its vector
        if self._one_rows is None:
            self._one_rows = _resolved(stage_one_rows, self.one_constants, t, self.one)
        else:
            self._one_rows(self.one_constants, t, self.one)
        return self.one

    def stage_two(
        self,
        s1: StageOne,
        vel: np.ndarray,
        nb: PaddedNeighbours,
        heard: StageOneHeard,
        theta_hat: np.ndarray,
        ref: ReferenceSample,
        k0: float,
        k: np.ndarray,
        L: np.ndarray,
        Gamma: np.ndarray,
        r: np.ndarray,
        b: np.ndarray,
    ) -> StageTwo:
        """As :func:`stage_two`, into this workspace (``s1`` may be its own)."""
        n_theta = np.shape(theta_hat)[1]
        if self.two.theta_hat_dot.shape[1] != n_theta:
            self.two = empty_stage_two(self.M, n_theta)
            self.theta_hat = np.empty((self.M, n_theta))
            self._two_rows = None
        gains = (k0, k, L, Gamma, r, b)
        if not _same(gains, self._two_constants_of):
            M = self.M
            self.two_constants = StageTwoConstants(
                k0=float(k0),
                k=np.empty(M),
                L=np.empty((M, 2, 2)),
                Gamma=np.empty((M, n_theta, n_theta)),
                r=np.empty(M),
                b=np.empty(M),
            )
            for dst, src in zip(self.two_constants[1:], gains[1:], strict=True):
                np.copyto(dst, src, casting="unsafe")
            self._two_constants_of = gains
            self._two_rows = None
        t = self.tick
        ins = [(t.w_j, nb.w), (self.theta_hat, theta_hat)]
        if s1 is not self.one or self._one_of[0] is not vel or self._one_of[1] is not nb:
            ins += [(t.vel, vel), (t.mask, nb.mask)]
        for dst, src in ins:
            np.copyto(dst, src, casting="unsafe")
        _copy_into(self.heard, heard)
        if s1 is not self.one:  # another evaluation's Stage I: copy it in
            _copy_into(self.one, s1)
        if ref is not self._ref:
            ref_vector(ref, t.ref)
            self._ref = ref
        records = (self.two_constants, t, self.heard, self.theta_hat, self.one, self.two)
        if self._two_rows is None:
            self._two_rows = _resolved(stage_two_rows, *records)
        else:
            self._two_rows(*records)
        return self.two


def _same(objects: tuple[object, ...], before: tuple[object, ...]) -> bool:
    """Whether ``objects`` are, one by one, the very objects of ``before`` (and as many)."""
    return len(objects) == len(before) and all(map(operator.is_, objects, before))
