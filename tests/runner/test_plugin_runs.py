"""Plug-in controllers in a run: a plain per-robot python controller from a file beside
the scenario runs in process and with one OS process per robot to the same recording;
a controller that raises, returns NaN or the wrong shape, dies or hangs stops the run
(exit 1) with a valid recording naming the robot, the kind and what happened; locality;
the continuous ideal plant needs a continuous-time face."""

from __future__ import annotations

import numpy as np
import pytest
from plugin_scenarios import run_plugin, scenario, write

from formation_ctrl.errors import ConfigError
from formation_ctrl.runner import run_scenario
from formation_ctrl.scenario import load_scenario


def _same(a, b) -> None:
    for name in ("pose", "vel", "tau", "tau_requested", "position_error"):
        np.testing.assert_allclose(
            getattr(a, name), getattr(b, name), rtol=0, atol=1e-9, err_msg=name
        )
    assert set(a.controller) == set(b.controller) == {"error", "ticks"}
    for name in a.controller:
        np.testing.assert_allclose(a.controller[name], b.controller[name], atol=1e-12)


@pytest.mark.parametrize("plant", ["ideal", "mujoco", "mujoco_planar"])
def test_python_controller_in_process_per_robot_and_processes_agree(plant, tmp_path):
    text = scenario(plant=plant)
    a, rec_a = run_plugin(tmp_path, text, "inproc")
    assert a.status == "completed", a.reason
    assert rec_a.theta_hat is None and rec_a.alpha is None
    assert np.all(np.isnan(rec_a.team["lyapunov"]))
    assert rec_a.controller["error"].shape == (rec_a.time.size, 3, 2)
    assert rec_a.controller["ticks"][-1, 0, 0] == a.ticks + 1
    _same(rec_a, run_plugin(tmp_path, text, "per", per_robot=True)[1])
    if plant == "ideal":
        b, rec_b = run_plugin(tmp_path, text, "proc", processes=True)
        assert b.status == "completed", b.reason
        _same(rec_a, rec_b)


@pytest.mark.parametrize(
    ("fail", "what"),
    [
        ("raise", "step raised RuntimeError: boom"),
        ("nan", "non-finite torque"),
        ("shape", "step returned shape (3,), not (2,) wheel torques"),
    ],
)
@pytest.mark.parametrize("processes", [False, True], ids=["in-process", "processes"])
def test_misbehaving_controller_stops_the_run(fail, what, processes, tmp_path):
    params = f"{{fail: {fail}, at: 3}}"
    text = scenario(controller=f"{{kind: python, entry: 'ctl/follow.py:Follow', params: {params}}}")
    outcome, data = run_plugin(tmp_path, text, fail, processes=processes, process_timeout=5.0)
    assert outcome.status == "stopped" and outcome.exit_code == 1
    assert what in outcome.reason and "python" in outcome.reason
    assert (
        ("robot_01" in outcome.reason)
        or ("(robot_01)" in outcome.reason)
        or (data.names[1] in outcome.reason)
    )
    assert data.status == "stopped" and data.stop_reason == outcome.reason
    assert outcome.ticks == 2  # ticks 0, 1 ran; the third step failed
    assert data.time.size >= 2


@pytest.mark.parametrize(("fail", "what"), [("hang", "hung"), ("exit", "exit code 3")])
def test_a_worker_that_hangs_or_dies_stops_the_run(fail, what, tmp_path):
    params = f"{{fail: {fail}, at: 3}}"
    text = scenario(controller=f"{{kind: python, entry: 'ctl/follow.py:Follow', params: {params}}}")
    outcome, data = run_plugin(tmp_path, text, fail, processes=True, process_timeout=1.0)
    assert outcome.status == "stopped" and outcome.exit_code == 1
    assert what in outcome.reason and data.names[1] in outcome.reason
    assert data.status == "stopped"


@pytest.mark.parametrize("kind", ["python", "do2008"])
def test_moving_a_robot_outside_the_discs_leaves_the_others_torques(kind, tmp_path):
    """Robot 2 is far from robots 0 and 1; moving it farther changes neither's torque."""
    if kind == "do2008":
        extra = "gains: {k0: 0.1, k: 2.0, L: 4.0, Gamma: 0.2, a_ij: 2.2, b_ij: 2.9}\n"
        controller = "{kind: do2008}"
    else:
        extra, controller = "", "{kind: python, entry: 'ctl/follow.py:Follow'}"
    near = scenario([[0.0, 0.5], [3.0, 0.5], [40.0, 0.0]], controller=controller, extra=extra)
    far = scenario([[0.0, 0.5], [3.0, 0.5], [80.0, 0.0]], controller=controller, extra=extra)
    place = "offsets: [[0.0, 0.0], [3.0, 0.0], "  # robot 2's place stays: only it moved
    far = far.replace(place + "[80.0, 0.0]]", place + "[40.0, 0.0]]")
    assert place + "[40.0, 0.0]]" in far
    a = run_plugin(tmp_path, near, "near")[1]
    b = run_plugin(tmp_path, far, "far")[1]
    np.testing.assert_array_equal(a.tau[:, :2], b.tau[:, :2])
    assert not np.array_equal(a.pose[:, 2], b.pose[:, 2])


def test_continuous_ideal_plant_needs_a_continuous_face(tmp_path):
    text = scenario().replace("{mode: sampled, substep: 0.002}", "{mode: continuous}")
    text = text.replace("control_dt: 0.01\n", "control_dt: null\n")
    sc = load_scenario(write(tmp_path, text)).resolve()
    with pytest.raises(ConfigError, match=r"continuous-time face .* 'python' has not"):
        run_scenario(sc, tmp_path / "c.rrd")
    assert not (tmp_path / "c.rrd").exists()
