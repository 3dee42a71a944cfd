"""The physical deviations (formation_ctrl.deviations): one base, every registered kind
acting on its side only, composed by the scenario in the documented order and recorded."""

from __future__ import annotations

import numpy as np
import pytest

from formation_ctrl.deviations import (
    DEVIATIONS,
    ORDER,
    AdaptationOptions,
    Deviation,
    compose,
)
from formation_ctrl.recording.reader import read_recording

BOX = (np.zeros(8), np.ones(8))
OPTIONS = {  # scenario options that turn each kind on
    "torque_limit": (300.0, AdaptationOptions()),
    "adaptation_off": (None, AdaptationOptions(enabled=False)),
    "anti_windup": (None, AdaptationOptions(freeze_while_saturated=True)),
    "projection": (None, AdaptationOptions(lower=BOX[0], upper=BOX[1])),
}


def test_the_order_is_the_documented_one():
    assert ORDER == ("torque_limit", "adaptation_off", "anti_windup", "projection")
    assert set(OPTIONS) == set(DEVIATIONS)


@pytest.mark.parametrize("name", ORDER)
def test_each_kind_is_one_deviation_that_the_scenario_turns_on_alone(name: str) -> None:
    deviations = compose(*OPTIONS[name])
    assert deviations.names == (name,)
    (part,) = deviations.parts
    assert isinstance(part, Deviation) and type(part) is DEVIATIONS[name]


@pytest.mark.parametrize("name", ORDER)
def test_each_kind_acts_on_its_own_side_only(name: str) -> None:
    """A torque deviation leaves the update rate alone, a rate deviation the torques."""
    (part,) = compose(*OPTIONS[name]).parts
    rng = np.random.default_rng(0)
    tau, theta_hat = np.array([[62.0, -66.0], [400.0, 52.0], [-268.0, 181.0]]), np.full((3, 8), 0.5)
    rate = 100.0 + np.abs(rng.normal(0.0, 9.0, (3, 8)))  # out of the box within 0.01 s
    saturated = np.array([True, False, False])
    delivered, flags = part.torque(tau, saturated)
    applied = part.rate(rate, theta_hat, saturated, 0.01)
    if name == "torque_limit":
        assert np.abs(delivered).max() == 300.0 and flags.tolist() == [True, True, False]
        assert applied is rate
    else:
        assert delivered is tau and flags is saturated
        assert not np.array_equal(applied, rate)


def test_the_paper_setting_composes_nothing():
    deviations = compose(None, AdaptationOptions())
    assert deviations.names == ()
    tau, rate = np.ones((2, 2)), np.ones((2, 8))
    assert deviations.torque(tau)[0] is tau
    assert deviations.rate(rate, rate, np.zeros(2, bool), None) is rate


def test_composed_in_order_whatever_the_options_say():
    options = AdaptationOptions(freeze_while_saturated=True, lower=BOX[0], upper=BOX[1])
    assert compose(10.0, options).names == ("torque_limit", "anti_windup", "projection")


def test_adaptation_off_is_composed_alone_and_freezes_even_outside_the_box():
    """With adaptation off nothing is updated: the projection has nothing to act on (it
    would otherwise pull an estimate outside the box back in)."""
    options = AdaptationOptions(
        enabled=False, freeze_while_saturated=True, lower=BOX[0], upper=BOX[1]
    )
    deviations = compose(10.0, options)
    assert deviations.names == ("torque_limit", "adaptation_off")
    rate = deviations.rate(np.ones((1, 8)), np.full((1, 8), 5.0), np.zeros(1, bool), 0.01)
    assert np.array_equal(rate, np.zeros((1, 8)))


def test_saturation_feeds_the_anti_windup():
    deviations = compose(1.0, AdaptationOptions(freeze_while_saturated=True))
    _, saturated = deviations.torque(np.array([[5.0, 0.0], [0.5, -0.5]]))
    assert saturated.tolist() == [True, False]
    rate = deviations.rate(np.ones((2, 8)), np.zeros((2, 8)), saturated, 0.01)
    assert rate[0].tolist() == [0.0] * 8 and rate[1].tolist() == [1.0] * 8


def test_a_run_records_its_deviations_beside_the_old_keys(smoke_recordings):
    """scenarios/smoke.yaml: the model's torque limit, the paper's update law."""
    extra = read_recording(smoke_recordings[0]).extra
    assert extra["deviations"] == "torque_limit"
    assert float(extra["torque_limit"]) > 0.0 and '"enabled":true' in extra["adaptation"]
