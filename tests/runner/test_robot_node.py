"""The wire format of a robot's controller in its own process: observations and messages
as raw float64 vectors round-trip field by field, and a RobotNode fed those vectors gives
exactly what its controller gives on the objects."""

from __future__ import annotations

import numpy as np
import pytest
from control_snapshots import random_snapshot

from formation_ctrl.controllers import RobotInfo
from formation_ctrl.controllers.base import (
    TeamMessages,
    TeamNeighbours,
    TeamObservation,
    TeamObstacles,
)
from formation_ctrl.controllers.do2008 import Do2008
from formation_ctrl.controllers.exchange import robot_messages, robot_observations, route
from formation_ctrl.controllers.registry import ControllerRef
from formation_ctrl.runner.robot_node import (
    RobotNode,
    pack_messages,
    pack_observations,
    unpack_messages,
    unpack_observation,
)
from formation_ctrl.sensing import gather, who_hears


def _team(seed: int = 3, n: int = 5):
    snap = random_snapshot(seed, n=n)
    in_range = who_hears(snap.pose[:, :2], 6.0)
    assert in_range.n_links > 0
    nb = TeamNeighbours(
        index=in_range.index,
        pose=gather(in_range, snap.pose),
        vel=gather(in_range, snap.vel),
        offset=gather(in_range, snap.offsets),
    )
    return snap, TeamObservation(0.25, snap.pose, snap.vel, snap.ref, nb)


def _same_observation(a, b) -> None:
    assert a.t == b.t
    for name in ("pose", "vel"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    for name in ("q_od", "q_od_dot", "q_od_ddot", "phi_od", "u_od", "u_od_ddot"):
        np.testing.assert_array_equal(getattr(a.ref, name), getattr(b.ref, name))
    for name in ("index", "pose", "vel", "offset"):
        np.testing.assert_array_equal(getattr(a.neighbours, name), getattr(b.neighbours, name))


def test_observations_and_messages_round_trip():
    _, obs = _team()
    flat, bounds = pack_observations(obs)
    assert flat.dtype == np.float64 and flat.ndim == 1
    sent = np.random.default_rng(0).standard_normal((5, 3))
    msgs = route(obs.neighbours.index, sent)
    mflat, mbounds = pack_messages(msgs, 5)
    for i in range(5):
        _same_observation(
            unpack_observation(flat[bounds[i] : bounds[i + 1]]), robot_observations(obs)[i]
        )
        got, want = unpack_messages(mflat[mbounds[i] : mbounds[i + 1]]), robot_messages(msgs)[i]
        np.testing.assert_array_equal(got.index, want.index)
        np.testing.assert_array_equal(got.data, want.data)
    none, _ = pack_messages(None, 5)
    assert unpack_messages(none[:1]) is None


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
def test_robot_node_equals_its_controller_on_objects(backend):
    snap, obs = _team()
    n = 5
    r, b = snap.dims.team(n)
    robots = [
        RobotInfo(i, f"r{i}", snap.offsets[i], float(r[i]), float(b[i]), 1.0, 6.0, 0.5, 0.002)
        for i in range(n)
    ]
    params = {"gains": snap.gains, "theta_hat0": snap.theta_hat, "backend": backend}
    nodes = [RobotNode(ControllerRef("do2008"), robot, params, robot.name) for robot in robots]
    ctrls = [Do2008(robot, params) for robot in robots]
    flat, bounds = pack_observations(obs)
    replies = np.array(
        [node.broadcast(flat[bounds[i] : bounds[i + 1]]) for i, node in enumerate(nodes)]
    )
    sent = np.array([c.broadcast(robot_observations(obs)[i]) for i, c in enumerate(ctrls)])
    assert np.all(replies[:, 0] == 1.0)
    np.testing.assert_array_equal(replies[:, 1:], sent)
    msgs = route(obs.neighbours.index, sent)
    mflat, mbounds = pack_messages(msgs, n)
    for i in range(n):
        out = nodes[i].step(mflat[mbounds[i] : mbounds[i + 1]])
        tau = ctrls[i].step(robot_observations(obs)[i], robot_messages(msgs)[i])
        series = ctrls[i].series()
        np.testing.assert_array_equal(out[:2], tau)
        np.testing.assert_array_equal(out[2:10], series["theta_hat"])
        np.testing.assert_array_equal(out[10:13], series["alpha"])
        np.testing.assert_array_equal(out[13:14], series["phi_ie"])
        assert nodes[i].series_layout() == [("theta_hat", 8), ("alpha", 3), ("phi_ie", 1)]
        np.testing.assert_array_equal(nodes[i].controller.theta_hat, ctrls[i].theta_hat)


def test_messages_of_padding_are_zeros_never_another_robots():
    index = np.array([[1, -1], [-1, -1]])
    msgs = route(index, np.array([[np.nan, np.inf], [2.0, 3.0]]))
    np.testing.assert_array_equal(msgs.data, [[[2.0, 3.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]]])
    assert isinstance(msgs, TeamMessages)


def test_route_gives_each_slot_its_senders_broadcast_and_refuses_unknown_senders():
    """The compiled exchange 2 equals the gather it replaced, and a slot naming a robot
    without a broadcast is an IndexError (never a read past the array)."""
    rng = np.random.default_rng(3)
    sent = rng.normal(size=(5, 4))
    index = np.array([[1, 2, -1], [0, -1, -1], [4, 3, 2], [-1, -1, -1], [0, 1, 2]])
    mask = index >= 0
    expected = np.where(mask[..., None], sent[np.where(mask, index, 0)], 0.0)
    np.testing.assert_array_equal(route(index, sent).data, expected)
    with pytest.raises(IndexError, match="sender without a broadcast"):
        route(np.array([[5, -1]]), sent)


def test_packed_observations_carry_each_robots_obstacles_and_lone_robots_too():
    """The team's gather (one vectorised pack): robot 1 hears nobody and senses two
    obstacles, robot 2 hears two robots and senses none; each robot's vector unpacks to
    its own rows, and the lengths are the layout's."""
    snap, obs = _team(n=3)
    index = np.array([[1, -1], [-1, -1], [0, 1]])
    pad = np.arange(3 * 2 * 3, dtype=float).reshape(3, 2, 3)
    nb = TeamNeighbours(index=index, pose=pad, vel=pad[..., :2] + 0.5, offset=-pad[..., 1:])
    ob = TeamObstacles(
        index=np.array([[4, -1], [2, 7], [-1, -1]]),
        point=np.arange(12.0).reshape(3, 2, 2) / 7.0,
        distance=np.array([[0.3, 0.0], [0.1, 0.2], [0.0, 0.0]]),
    )
    obs = TeamObservation(1.5, snap.pose, snap.vel, snap.ref, nb, ob)
    flat, bounds = pack_observations(obs)
    np.testing.assert_array_equal(np.diff(bounds), [18 + 2 + 8 + 4, 20 + 8, 20 + 16])
    for i, want in enumerate(robot_observations(obs)):
        got = unpack_observation(flat[bounds[i] : bounds[i + 1]])
        _same_observation(got, want)
        for name in ("index", "point", "distance"):
            np.testing.assert_array_equal(
                getattr(got.obstacles, name), getattr(want.obstacles, name)
            )
    msgs = TeamMessages(index=index, data=np.arange(12.0).reshape(3, 2, 2))
    mflat, mbounds = pack_messages(msgs, 3)
    np.testing.assert_array_equal(np.diff(mbounds), [2 + 3, 2, 2 + 6])
    for i, want in enumerate(robot_messages(msgs)):
        got = unpack_messages(mflat[mbounds[i] : mbounds[i + 1]])
        np.testing.assert_array_equal(got.index, want.index)
        np.testing.assert_array_equal(got.data, want.data)


def _obs_vector(o) -> np.ndarray:
    """One robot's ``OBS`` written out from the layout of runner/robot_node.py."""
    r = o.ref
    ref = [*r.q_od, *r.q_od_dot, *r.q_od_ddot, r.phi_od, r.phi_od_dot, r.phi_od_ddot]
    ref += [r.u_od, r.u_od_dot, r.u_od_ddot]
    nb, ob = o.neighbours, o.obstacles
    rows = np.column_stack([nb.index, nb.pose, nb.vel, nb.offset]).ravel()
    sensed = np.column_stack([ob.index, ob.point, ob.distance]).ravel()
    return np.concatenate(
        [[o.t], ref, o.pose, o.vel, [len(nb.index)], rows, [len(ob.index)], sensed]
    )


@pytest.mark.parametrize(("seed", "n"), [(0, 2), (1, 10), (2, 30)])
def test_the_compiled_packing_is_the_layout_robot_by_robot(seed, n):
    """The host's one compiled pass over the team gives, robot by robot, the vectors the
    layout spells out (a robot that hears nobody and senses nothing included), and the
    messages likewise."""
    _, obs = _team(seed, n)
    rng = np.random.default_rng(seed)
    k = 3
    index = np.where(
        np.arange(k) < rng.integers(0, k + 1, size=(n, 1)), rng.integers(0, 9, (n, k)), -1
    )
    ob = TeamObstacles(index=index, point=rng.normal(size=(n, k, 2)), distance=rng.random((n, k)))
    obs = TeamObservation(obs.t, obs.pose, obs.vel, obs.ref, obs.neighbours, ob)
    flat, bounds = pack_observations(obs)
    for i, o in enumerate(robot_observations(obs)):
        np.testing.assert_array_equal(flat[bounds[i] : bounds[i + 1]], _obs_vector(o))
    sent = rng.normal(size=(n, 4))
    msgs = route(obs.neighbours.index, sent)
    mflat, mbounds = pack_messages(msgs, n)
    for i, m in enumerate(robot_messages(msgs)):
        want = np.concatenate([[len(m.index), 4], np.column_stack([m.index, m.data]).ravel()])
        np.testing.assert_array_equal(mflat[mbounds[i] : mbounds[i + 1]], want)
