"""The compiled samplers of the reference curves (formation_ctrl/control/compiled/curves.py)
against the curves' own ``sample`` (eq. 8-9 of [Do2008]): every field, along each curve;
and a run's :class:`CompiledReference`: its samples and its vectors the same numbers."""

from __future__ import annotations

import numpy as np
import pytest

from formation_ctrl.control.compiled.curves import (
    SAMPLE_SIZE,
    CompiledReference,
    compiled_form,
    compiled_reference,
    sample_row,
)
from formation_ctrl.control.compiled.records import REF_SIZE, ref_vector
from formation_ctrl.reference import Circle, Sinusoid, StraightLine, WaypointSpline

CURVES = {
    "sinusoid": Sinusoid(amplitude=10.0, wavenumber=0.1, s_dot=2.0, s0=0.3),
    "line": StraightLine(start=(1.0, -2.0), heading=0.7, speed=1.5),
    "circle_ccw": Circle(center=(2.0, 1.0), radius=8.0, speed=1.2, phase0=0.4),
    "circle_cw": Circle(center=(0.0, 0.0), radius=3.0, speed=0.5, phase0=-1.0, ccw=False),
}
FIELDS = (
    "q_od",
    "q_od_dot",
    "q_od_ddot",
    "phi_od",
    "phi_od_dot",
    "phi_od_ddot",
    "u_od",
    "u_od_dot",
    "u_od_ddot",
)


@pytest.mark.parametrize("name", sorted(CURVES))
def test_the_compiled_sample_is_the_curves(name: str) -> None:
    curve = CURVES[name]
    code, prm = compiled_form(curve)
    row = np.empty(SAMPLE_SIZE)
    for t in np.random.default_rng(5).uniform(0.0, 120.0, 200):
        sample_row(code, prm, t, row)
        ref = curve.sample(t)
        want = np.concatenate([np.atleast_1d(getattr(ref, f)) for f in FIELDS])
        np.testing.assert_allclose(row, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())


def test_the_spline_has_no_compiled_sampler() -> None:
    spline = WaypointSpline([[0.0, 0.0], [10.0, 4.0], [20.0, 0.0]], speed=2.0)
    assert compiled_form(spline) is None
    assert compiled_form(object()) is None
    assert compiled_reference(spline) is spline


@pytest.mark.parametrize("name", sorted(CURVES))
def test_a_runs_reference_gives_the_same_numbers_as_samples_and_as_vectors(name: str) -> None:
    """What the Python tick takes (a sample, written by ``ref_vector`` as the law does) and
    what compiled ticks take (``vectors``) are equal bit for bit, and are the compiled row."""
    ref = compiled_reference(CURVES[name])
    assert isinstance(ref, CompiledReference)
    times = np.random.default_rng(7).uniform(0.0, 120.0, 300)
    vectors = ref.vectors(times, np.empty((times.size, REF_SIZE)))
    row = np.empty(SAMPLE_SIZE)
    for t, vector in zip(times, vectors, strict=True):
        sample = ref.sample(t)
        np.testing.assert_array_equal(ref_vector(sample, np.empty(REF_SIZE)), vector)
        sample_row(ref.curve, ref.prm, t, row)
        got = np.concatenate([np.atleast_1d(getattr(sample, f)) for f in FIELDS])
        np.testing.assert_array_equal(got, row)
    assert ref.u_od_bounds(0.0, 10.0) == CURVES[name].u_od_bounds(0.0, 10.0)
