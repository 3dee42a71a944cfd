"""examples/controllers/potential_field.py, the example of docs/controllers.md, through
the testing helpers (formation_ctrl.controllers.testing): its scenario names it, it is
local, it rejects unknown params, and it brings the smoke team to its places."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
import yaml
from conftest import ROOT

from formation_ctrl.controllers import Controller
from formation_ctrl.controllers.testing import (
    Tick,
    check_locality,
    close_loop,
    exchange,
    make_team,
    observations,
    robot_infos,
)
from formation_ctrl.plants.ideal import IdealPlant
from formation_ctrl.reference import Sinusoid
from formation_ctrl.scenario import load_scenario

REPO = ROOT
EXAMPLE = REPO / "examples" / "controllers"
SCENARIO = yaml.safe_load((EXAMPLE / "potential_field.yaml").read_text())


def _example_class() -> type[Controller]:
    """The class the scenario's ``controller.entry`` names, loaded from its file."""
    file, name = SCENARIO["controller"]["entry"].split(":")
    spec = importlib.util.spec_from_file_location("potential_field_example", EXAMPLE / file)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return getattr(module, name)


PotentialField = _example_class()
PARAMS = SCENARIO["controller"]["params"]


def test_the_scenario_names_a_controller_written_against_the_public_api():
    assert SCENARIO["controller"]["kind"] == "python"
    assert issubclass(PotentialField, Controller)
    source = (EXAMPLE / "potential_field.py").read_text()
    imports = [line for line in source.splitlines() if line.startswith(("import", "from"))]
    assert imports == [
        "import numpy as np",
        "from formation_ctrl.controllers import Controller, Observation, RobotInfo",
    ]


def test_unknown_params_are_refused_in_one_line():
    info = robot_infos(np.zeros((1, 2)))[0]
    with pytest.raises(ValueError, match=r"^unknown parameter 'k_attr'; allowed: k_att, k_rep"):
        PotentialField(info, {"k_attr": 1.0})


@pytest.mark.parametrize("seed", range(4))
def test_a_robot_outside_the_disc_changes_nothing(seed):
    rng = np.random.default_rng(seed)
    ref = Sinusoid()
    pose = np.column_stack([rng.uniform(-6, 6, (6, 2)), rng.uniform(-3, 3, 6)])
    ticks = [Tick(t, pose, rng.uniform(0, 2, (6, 2)), ref.sample(t)) for t in (0.0, 0.01)]
    infos = robot_infos(rng.uniform(-10, 10, (6, 2)), torque_limit=300.0)
    assert check_locality(PotentialField, infos, PARAMS, ticks, moved=2, to=[80.0, 80.0]) > 0


def test_repulsion_pushes_a_robot_away_from_one_it_heard():
    """Two robots 2 m apart, both on their places: the one behind is slowed."""
    ref = Sinusoid(amplitude=0.0).sample(0.0)  # along x at 2 m/s
    offsets = np.array([[0.0, 0.0], [2.0, 0.0]])
    pose = np.array([[*ref.q_od, 0.0], [*(ref.q_od + offsets[1]), 0.0]])
    vel = np.array([[ref.u_od, 0.0]] * 2)
    infos = robot_infos(offsets)
    alone, crowded = (make_team(PotentialField, infos, PARAMS) for _ in range(2))
    far = Tick(0.0, pose + np.array([[0.0, 0.0, 0.0], [50.0, 0.0, 0.0]]), vel, ref)
    near = Tick(0.0, pose, vel, ref)
    tau_far = exchange(alone, observations(far, infos)[0])
    tau_near = exchange(crowded, observations(near, infos)[0])
    assert np.all(tau_near[0] < tau_far[0])


def test_smoke_team_reaches_its_places_on_the_ideal_plant():
    run = load_scenario(REPO / "scenarios" / "smoke.yaml").resolve()
    infos = robot_infos(run.offsets, torque_limit=SCENARIO["torque_limit"])
    team = make_team(PotentialField, infos, PARAMS)
    plant = IdealPlant(run.params[0], run.pose0, omega0=run.omega0)
    trace = close_loop(plant, team, infos, run.reference, SCENARIO["control_dt"], 10.0)
    q_od = run.reference.sample(trace.t[-1]).q_od
    final = np.linalg.norm(trace.pose[-1, :, :2] - q_od - run.offsets, axis=1)
    assert final.max() < 0.01


def test_the_example_runs_through_the_cli_in_process_and_processes(tmp_path):
    """The README's example as a user runs it: ``formation-ctrl run`` on its scenario
    (``kind: python``, the entry a file beside the scenario), in this process and with one
    OS process per robot, to the same recording."""
    from formation_ctrl.cli import main
    from formation_ctrl.recording.reader import read_recording

    runs = {}
    for mode in ("in-process", "processes"):
        out = tmp_path / f"{mode}.rrd"
        args = ["run", str(EXAMPLE / "potential_field.yaml"), "-o", str(out), "--horizon", "2"]
        assert main(args + (["--processes"] if mode == "processes" else [])) == 0
        runs[mode] = read_recording(out)
        assert runs[mode].status == "completed"
        assert runs[mode].time[-1] == pytest.approx(2.0)
    np.testing.assert_allclose(runs["processes"].pose, runs["in-process"].pose, rtol=0, atol=1e-9)
    np.testing.assert_allclose(runs["processes"].tau, runs["in-process"].tau, rtol=0, atol=1e-9)
