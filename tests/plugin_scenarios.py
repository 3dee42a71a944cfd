"""A plain per-robot python controller written only against the public interface, and
scenarios that run it from a file beside them (``kind: python``), for the plug-in tests."""

from __future__ import annotations

import textwrap
from pathlib import Path

from conftest import run_text

CONTROLLER = '''\
import time

import numpy as np

from formation_ctrl.controllers import Controller


class Follow(Controller):
    """A proportional formation law on what the robot heard (a test controller)."""

    series_columns = {"error": ("x", "y")}

    def __init__(self, robot, params):
        super().__init__(robot, params)
        unknown = set(params) - {"gain", "fail", "at"}
        if unknown:
            raise ValueError(f"unknown params {sorted(unknown)}")
        self.gain = float(params.get("gain", 40.0))
        self.fail, self.at, self.ticks = params.get("fail"), int(params.get("at", 3)), 0
        self.e = np.zeros(2)

    def broadcast(self, obs):
        self.e = obs.pose[:2] - (obs.ref.q_od + self.robot.offset)
        return self.e.copy()

    def step(self, obs, messages=None):
        self.ticks += 1
        e = self.e.copy()
        for data in messages.data:  # consensus on the formation errors heard
            e += 0.5 * (self.e - data)
        for p, l in zip(obs.neighbours.pose, obs.neighbours.offset):
            e += 0.01 * ((obs.pose[:2] - self.robot.offset) - (p[:2] - l))
        h = np.array([np.cos(obs.pose[2]), np.sin(obs.pose[2])])
        push = -self.gain * float(e @ h) + 10.0 * (obs.ref.u_od - obs.vel[0])
        turn = self.gain * float(h[0] * -e[1] + h[1] * e[0]) - 5.0 * obs.vel[1]
        tau = np.array([push + turn, push - turn])
        if self.fail and self.ticks >= self.at and self.robot.index == 1:
            if self.fail == "raise":
                raise RuntimeError("boom")
            if self.fail == "nan":
                tau[0] = np.nan
            if self.fail == "shape":
                return np.zeros(3)
            if self.fail == "hang":
                time.sleep(60)
            if self.fail == "exit":
                import os

                os._exit(3)
        return tau

    def series(self):
        return {"error": self.e.copy(), "ticks": float(self.ticks)}


class Sees(Follow):
    """Follow, recording what it sensed of the world: how many obstacles, and the
    distance and closest point of the nearest (-1 without any)."""

    def step(self, obs, messages=None):
        self.seen = obs.obstacles
        return super().step(obs, messages)

    def series(self):
        ob = self.seen
        k = int(np.argmin(ob.distance)) if len(ob) else None
        nearest = [-1.0, -1.0, -1.0] if k is None else [ob.distance[k], *ob.point[k]]
        return {"obstacles": float(len(ob)), "nearest": np.array(nearest)}


class NotAController:
    pass
'''


def scenario(
    positions: list[list[float]] | None = None,
    *,
    controller: str = "{kind: python, entry: 'ctl/follow.py:Follow', params: {gain: 40.0}}",
    plant: str = "ideal",
    horizon: float = 0.2,
    extra: str = "",
) -> str:
    """Three robots near their places (0 and 1 within each other's disc, 2 far away),
    the controller ``controller`` (YAML flow mapping), no gains section."""
    positions = positions or [[0.0, 0.5], [3.0, 0.5], [40.0, 0.0]]
    return (
        textwrap.dedent(f"""\
        name: plugin
        horizon: {horizon}
        team:
          count: {len(positions)}
          model: diffdrive/diffdrive.xml
          R_lo: 1.0
          R_hi: 5.0
          positions: {positions}
          headings: {{mode: explicit, values: {[0.0] * len(positions)}}}
          omega0: [6.6, 6.6]
        formation:
          offsets: {[[p[0], 0.0] for p in positions]}
        reference: {{kind: line, start: [0.0, 0.0], heading: 0.0, speed: 1.0}}
        controller: {controller}
        plant:
          kind: {plant}
          ideal: {{mode: sampled, substep: 0.002}}
        control_dt: 0.01
        record: {{rate: 100.0}}
        """)
        + extra
    )


def write(tmp_path: Path, text: str, name: str = "plugin.yaml") -> Path:
    """``text`` as a scenario file in ``tmp_path``, with the controller file beside it."""
    (tmp_path / "ctl").mkdir(exist_ok=True)
    (tmp_path / "ctl" / "follow.py").write_text(CONTROLLER)
    path = tmp_path / name
    path.write_text(text)
    return path


def run_plugin(tmp_path: Path, text: str, name: str, **kwargs):
    """Run ``text`` written by :func:`write` (so that its controller file is beside it):
    (outcome, recording), as :func:`conftest.run_text`."""
    write(tmp_path, text, f"{name}.yaml")
    return run_text(text, tmp_path, name, base=tmp_path, **kwargs)
