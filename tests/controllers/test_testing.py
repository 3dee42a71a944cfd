"""formation_ctrl.controllers.testing: the ideal channel, the two exchanges, and the two
checks fail when they should (a wrong team face, a controller that peeks)."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import pytest
from conftest import ROOT

from formation_ctrl.controllers import Controller
from formation_ctrl.controllers.testing import (
    Tick,
    check_locality,
    check_team_face,
    close_loop,
    exchange,
    make_team,
    observations,
    robot_infos,
)
from formation_ctrl.params import PAPER_ROBOT
from formation_ctrl.plants.ideal import IdealPlant
from formation_ctrl.reference import StraightLine

REF = StraightLine(speed=1.0)


class Neighbourly(Controller):
    """tau = [sum of heard x, sum of heard broadcasts]: shows what reached the robot."""

    kind = "neighbourly"

    def broadcast(self, obs):
        return np.array([10.0 * self.robot.index + obs.pose[1]])

    def step(self, obs, messages=None):
        self.messages = messages
        return np.array([obs.neighbours.pose[:, 0].sum(), messages.data.sum()])


class Quiet(Controller):
    """Broadcasts nothing; tau = [number heard, 0]."""

    def step(self, obs, messages=None):
        self.messages = messages
        return np.array([float(len(obs.neighbours)), 0.0])


class Peeking(Controller):
    """Cheats: shares every robot's pose through a class attribute (global state)."""

    seen: ClassVar[dict[int, np.ndarray]] = {}

    def step(self, obs, messages=None):
        Peeking.seen[self.robot.index] = obs.pose.copy()
        return np.array([sum(p[0] for p in Peeking.seen.values()), 0.0])


def _line_tick(xs, t=0.0, R_vel=None):
    xs = np.asarray(xs, dtype=float)
    pose = np.column_stack([xs, np.zeros_like(xs), np.zeros_like(xs)])
    vel = np.zeros((xs.size, 2)) if R_vel is None else R_vel
    return Tick(t, pose, vel, REF.sample(t))


def test_observations_hold_exactly_the_robots_inside_each_disc():
    """Disc strictly inside, per receiver radius (asymmetric), with the senders' offsets."""
    offsets = np.arange(8.0).reshape(4, 2)
    infos = robot_infos(offsets)
    infos[3] = robot_infos(offsets, R_hi=9.0)[3]
    obs, heard = observations(_line_tick([0.0, 4.0, 9.0, 12.0]), infos)
    assert [list(o.neighbours.index) for o in obs] == [[1], [0], [3], [1, 2]]
    np.testing.assert_array_equal(obs[3].neighbours.offset, offsets[[1, 2]])
    np.testing.assert_array_equal(obs[3].neighbours.pose[:, 0], [4.0, 9.0])
    assert heard.dense()[3, 1] and not heard.dense()[1, 3]
    # exactly R_hi away is outside
    obs, _ = observations(_line_tick([0.0, 5.0]), robot_infos(offsets[:2]))
    assert len(obs[0].neighbours) == len(obs[1].neighbours) == 0


def test_broadcasts_reach_the_robots_that_heard_the_sender_only():
    infos = robot_infos(np.zeros((3, 2)))
    team = make_team(Neighbourly, infos, {})
    tau = exchange(team, observations(_line_tick([0.0, 4.0, 20.0]), infos)[0])
    np.testing.assert_array_equal(tau, [[4.0, 10.0], [0.0, 0.0], [0.0, 0.0]])
    np.testing.assert_array_equal(team[0].messages.index, [1])
    assert team[2].messages.data.shape == (0, 1)


def test_a_controller_that_broadcasts_nothing_gets_no_messages():
    infos = robot_infos(np.zeros((2, 2)))
    team = make_team(Quiet, infos, {})
    tau = exchange(team, observations(_line_tick([0.0, 1.0]), infos)[0])
    np.testing.assert_array_equal(tau, [[1.0, 0.0], [1.0, 0.0]])
    assert team[0].messages is None and team[1].messages is None


@pytest.mark.parametrize("bad", [np.zeros(3), np.array([np.nan, 0.0]), 1.0])
def test_a_bad_torque_names_the_robot(bad):
    class Bad(Quiet):
        def step(self, obs, messages=None):
            return bad if self.robot.index == 1 else np.zeros(2)

    infos = robot_infos(np.zeros((2, 2)))
    with pytest.raises(ValueError, match=r"^robot 1 \(Bad\): step returned .*allowed: a finite"):
        exchange(make_team(Bad, infos, {}), observations(_line_tick([0.0, 10.0]), infos)[0])


def test_check_team_face_passes_a_true_face_and_names_the_robot_of_a_wrong_one():
    infos = robot_infos(np.zeros((3, 2)))
    ticks = [_line_tick([0.0, 3.0, 6.0], t=0.1 * k) for k in range(3)]

    def true_face(t, pose, vel, ref, heard):
        return np.column_stack([heard.count.astype(float), np.zeros(3)])

    def wrong_face(t, pose, vel, ref, heard):
        out = true_face(t, pose, vel, ref, heard)
        out[2, 1] += 1e-9 if t > 0.15 else 0.0
        return out

    assert check_team_face(true_face, Quiet, infos, {}, ticks) == 0.0
    with pytest.raises(AssertionError, match=r"^tick 2 \(t = 0.2 s\), robot 2: team face"):
        check_team_face(wrong_face, Quiet, infos, {}, ticks, atol=1e-12)
    with pytest.raises(AssertionError, match="shape"):
        check_team_face(lambda *a: np.zeros((2, 2)), Quiet, infos, {}, ticks)


def test_check_locality_catches_a_controller_that_peeks():
    infos = robot_infos(np.zeros((3, 2)))
    ticks = [_line_tick([0.0, 3.0, 40.0])]
    Peeking.seen.clear()
    with pytest.raises(AssertionError, match="moving robot 2 outside robot 0's disc changed"):
        check_locality(Peeking, infos, {}, ticks, moved=2, to=[60.0, 0.0])
    assert check_locality(Quiet, infos, {}, ticks, moved=2, to=[60.0, 0.0]) == 2


def test_check_locality_spares_what_a_broadcast_may_relay():
    """Robot 0 hears 1, 1 hears 2: with broadcasts, 2 may reach 0 through 1; robot 0 is
    then not compared, and nothing left to compare is an error."""
    infos = robot_infos(np.zeros((3, 2)))
    ticks = [_line_tick([0.0, 4.0, 8.0])]
    assert check_locality(Quiet, infos, {}, ticks, moved=2, to=[8.0, 1.0]) == 1
    with pytest.raises(AssertionError, match="nothing was compared"):
        check_locality(Neighbourly, infos, {}, ticks, moved=2, to=[8.0, 1.0])


def test_close_loop_drives_the_plant_with_the_torques_it_records():
    class Constant(Quiet):
        def step(self, obs, messages=None):
            return np.array([20.0, 10.0])

    pose0 = np.array([[0.0, 0.0, 0.0], [0.0, 30.0, 1.0]])
    infos = robot_infos(np.zeros((2, 2)))
    trace = close_loop(
        IdealPlant(PAPER_ROBOT, pose0), make_team(Constant, infos, {}), infos, REF, 0.01, 0.5
    )
    assert trace.t.shape == (50,) and trace.pose.shape == (50, 2, 3)
    np.testing.assert_allclose(trace.t, 0.01 * np.arange(50), atol=1e-12)
    np.testing.assert_array_equal(trace.pose[0], pose0)
    assert np.all(trace.tau == [20.0, 10.0]) and trace.contacts.sum() == 0
    direct = IdealPlant(PAPER_ROBOT, pose0)
    direct.apply(np.tile([20.0, 10.0], (2, 1)))
    for _ in range(49):
        direct.advance(0.01)
    np.testing.assert_array_equal(trace.pose[-1], direct.read().pose)


def test_the_guide_s_testing_example_runs():
    """docs/controllers.md's "Testing your own controller" block, with a controller that
    drives both wheels at 50 N m times its 'gain'."""

    class MyController(Quiet):
        def step(self, obs, messages=None):
            return np.full(2, 50.0 * self.params["gain"])

    guide = (ROOT / "docs" / "controllers.md").read_text()
    block = guide.split("## Testing your own controller")[1].split("```python\n")[1]
    namespace = {"MyController": MyController}
    exec(compile(block.split("```")[0], "docs/controllers.md", "exec"), namespace)
    assert namespace["tau"].shape == (3, 2) and np.all(namespace["tau"] == 75.0)
    assert namespace["trace"].pose.shape == (3000, 3, 3)
