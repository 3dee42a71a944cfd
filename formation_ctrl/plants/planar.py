"""The planar MuJoCo plant: N robots as planar velocity-level models, driven by wheel torques.

Each robot is :func:`formation_ctrl.models.planar_model.planar_spec` of a robot of ``models/``
(by default ``models/diffdrive``): a chassis with slides x, y and a yaw hinge at P0, the
wheel speeds of eq. (4) of [Do2008] as fixed tendons carrying the motors, the wheel
damping and spin inertia, and a stiffly damped tendon on the lateral velocity of P0 in
place of the wheels' contacts with a floor. It reproduces eq. (5) at a fraction of the
cost of the contact model (no floor contacts, three degrees of freedom per robot instead
of eight), and robot–robot hull contacts are detected as on :class:`MujocoPlant`.

The tendons' cos phi, sin phi coefficients (``model.wrap_prm``) are rewritten for every
robot before every physics step (one compiled loop,
:func:`formation_ctrl.plants.compiled.write_heading_coefficients`): ``advance`` makes one
``mj_step`` per physics step. Holding them over a 10 ms control period instead
(``set_heading_coefficients`` once, then ``mj_step(m, d, 5)``) was measured 2-5x less
accurate on the profiles of ``benchmarks/agreement.py`` (position error
0.29 / 0.73 / 0.09 / 3.1 mm instead of 0.06 / 0.16 / 0.06 / 0.61 mm, lateral slip up to
3.5 instead of 0.72 mm/s), for a saving of about 3 % (the rewrite costs ~40 us per step
at N = 1000 against ~1.2-1.5 ms for the step itself; ~75 us when vectorised in numpy).

The world is built with the same O(N log N) decimal attach tree as the contact model
(:func:`formation_ctrl.plants.mujoco.attach_team`), names ``robot_<i>/…``.

Cost of one 2 ms physics step, CPU time, robots on a 4 m grid under random torques
(``python -m benchmarks.agreement --sizes 10 100 1000``, both models in one run
on the 2-core machine loaded by other jobs): N = 10: 37 us (contact model 118 us), N = 100:
162 us (1.17 ms), N = 1000: 1.56 ms (13.9 ms), i.e. 1.3x real time for the physics of
1000 robots where the contact model reaches 0.14x.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from formation_ctrl.errors import ConfigError, ModelError
from formation_ctrl.models.loader import compile_robot
from formation_ctrl.models.planar_model import (
    JOINTS,
    LATERAL,
    LATERAL_DAMPING,
    TIMESTEP,
    WHEEL_TENDONS,
    planar_spec,
)
from formation_ctrl.params import DiffDriveParams
from formation_ctrl.plants.base import StepReport, TeamState, scenario_world
from formation_ctrl.plants.compiled import cos_sin, planar_rates, write_heading_coefficients
from formation_ctrl.plants.ideal import initial_varpi, team_pose0
from formation_ctrl.plants.memory import compile_world, new_data
from formation_ctrl.plants.mujoco import (
    CHASSIS,
    DEFAULT_MODEL,
    RobotModel,
    WorldPlant,
    attach_team,
    empty_world,
    geom_robots,
    load_robot_spec,
    robot_params,
    set_ctrl_limit,
    team_ids,
    team_model_path,
)
from formation_ctrl.world import StaticWorld
from formation_ctrl.world.mujoco import add_obstacles

if TYPE_CHECKING:
    from formation_ctrl.scenario.resolve import ResolvedScenario


@dataclass(frozen=True)
class PlanarIndex:
    """Addresses of every robot's elements in the compiled world.

    ``qpos``, ``qvel``: (N, 3) of x, y, yaw of P0; ``ctrl``: (N, 2) motors of the right and
    left wheel; ``wrap``: (N, 6) ``wrap_prm`` addresses of the coefficients that hold the
    heading, [right x, right y, left x, left y, lateral x, lateral y]; ``chassis``: body
    ids; ``geom_robot``: (ngeom,) robot index of every geom.
    """

    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    wrap: np.ndarray
    chassis: np.ndarray
    geom_robot: np.ndarray

    @classmethod
    def of(cls, model: mujoco.MjModel, n: int) -> PlanarIndex:
        J, T = mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_TENDON
        joints = np.stack([team_ids(model, n, J, name) for name in JOINTS], axis=1)
        tendons = np.stack(
            [team_ids(model, n, T, name) for name in (*WHEEL_TENDONS, LATERAL)], axis=1
        )
        acts = np.stack(
            [team_ids(model, n, mujoco.mjtObj.mjOBJ_ACTUATOR, name) for name in WHEEL_TENDONS],
            axis=1,
        )
        if np.any(model.actuator_trnid[acts, 0] != tendons[:, :2]):
            raise ModelError("actuators right_wheel/left_wheel must drive the wheel tendons")
        wrap = (model.tendon_adr[tendons][:, :, None] + np.arange(2)).reshape(n, 6)
        if np.any(model.wrap_objid[wrap] != np.tile(joints[:, :2], 3)):
            raise ModelError("the tendons' first two coefficients must be of root_x, root_y")
        chassis = team_ids(model, n, mujoco.mjtObj.mjOBJ_BODY, CHASSIS)
        return cls(
            qpos=model.jnt_qposadr[joints],
            qvel=model.jnt_dofadr[joints],
            ctrl=acts,
            wrap=wrap,
            chassis=chassis,
            geom_robot=geom_robots(model, chassis),
        )


def build_planar_world(
    n: int,
    model: RobotModel = DEFAULT_MODEL,
    lateral_damping: float = LATERAL_DAMPING,
    timestep: float = TIMESTEP,
    integrator: str = "implicitfast",
    obstacles: StaticWorld | None = None,
) -> tuple[mujoco.MjSpec, DiffDriveParams]:
    """A world of ``n`` planar robots named ``robot_<i>/…`` (no floor) with the static
    geoms of ``obstacles``, and the paper's parameters of the robot ``model`` they are
    built from."""
    robot = load_robot_spec(model)
    source = str(model) if not isinstance(model, mujoco.MjSpec) else f"spec '{model.modelname}'"
    compiled = compile_robot(robot, source)
    try:
        planar = planar_spec(compiled, robot.modelname, lateral_damping, timestep, integrator)
    except ModelError as err:
        raise ConfigError(f"{source}: {err}") from None
    world = empty_world(planar, n)
    if obstacles is not None:
        add_obstacles(world, obstacles)
    attach_team(world, planar, n)
    return world, robot_params(compiled)


class PlanarPlant(WorldPlant):
    """N planar robots of ``model_path`` in one MuJoCo world: a
    :class:`~formation_ctrl.plants.base.Plant` (see the module docstring).

    ``pose0`` (N, 3) [x, y, phi] of P0; initial speeds as ``omega0`` (wheel speeds) or
    ``vel0`` ([v, w]). Options: ``timestep`` [s] (default 2 ms), ``lateral_damping``
    [N s/m] (default 1e6), ``integrator`` (one of
    :data:`formation_ctrl.models.planar_model.INTEGRATORS`, default implicitfast) and the wheel
    ``torque_limit`` [N m] (``math.inf``: unlimited; default the model's actuator range).
    ``world``: static obstacles built into the world (the model has no floor: a floor
    friction does not apply).
    """

    def __init__(
        self,
        pose0: np.ndarray,
        omega0: np.ndarray | None = None,
        vel0: np.ndarray | None = None,
        model_path: RobotModel = DEFAULT_MODEL,
        t0: float = 0.0,
        timestep: float | None = None,
        lateral_damping: float | None = None,
        integrator: str | None = None,
        torque_limit: float | None = None,
        world: StaticWorld | None = None,
    ) -> None:
        pose0 = team_pose0(pose0)
        n = pose0.shape[0]
        if timestep is not None and not timestep > 0.0:
            raise ConfigError(f"timestep must be positive, got {timestep}")
        options = (
            model_path,
            LATERAL_DAMPING if lateral_damping is None else lateral_damping,
            TIMESTEP if timestep is None else timestep,
            "implicitfast" if integrator is None else integrator.lower(),
            world,
        )
        self.spec, self.params = build_planar_world(n, *options)
        self.model = compile_world(
            self.spec,
            n,
            lambda k: build_planar_world(k, *options)[0],
            f"planar MuJoCo world of {n} robots",
        )
        self.index = PlanarIndex.of(self.model, n)
        if torque_limit is not None:
            set_ctrl_limit(self.model, self.index.ctrl, torque_limit)
        self._r, self._b = self.params.r, self.params.b
        self._pose0 = pose0.copy()
        self._vel0 = initial_varpi(omega0, vel0, n, self._r, self._b)
        self._t0 = float(t0)
        self._yaw = self.index.qpos[:, 2].copy()  # used every physics step
        self._wrap_prm = self.model.wrap_prm  # a view of the model
        self.data = self.initial_data()
        self._ready()

    @classmethod
    def from_scenario(cls, sc: ResolvedScenario, pose0: np.ndarray) -> PlanarPlant:
        """The planar model of the team's one robot at ``plant.mujoco_planar``'s timestep
        and lateral damping, its actuators unclamped (the runner applies the limit)."""
        settings = sc.plant_settings
        return cls(
            pose0,
            omega0=sc.omega0,
            model_path=team_model_path(sc),
            timestep=settings.timestep,
            lateral_damping=settings.lateral_damping,
            torque_limit=math.inf,
            world=scenario_world(sc),
        )

    def initial_data(self) -> mujoco.MjData:
        """A fresh MjData at the initial poses and speeds (lateral velocity 0), with the
        tendon coefficients set for the initial headings.

        The poses go into ``qpos``, not ``qpos0``: a slide or hinge joint's ``qpos0`` is
        its reference (the body sits at its model position when qpos = qpos0), so the
        model keeps qpos0 = 0 and qpos is the pose itself. (A reset of MuJoCo's data after
        an instability puts every robot at the origin; the runner stops on it.)"""
        m, ix = self.model, self.index
        d = new_data(m, f"planar MuJoCo world of {self.n} robots")
        d.time = self._t0
        d.qpos[ix.qpos] = self._pose0
        phi = self._pose0[:, 2]
        d.qvel[ix.qvel[:, 0]] = self._vel0[:, 0] * np.cos(phi)
        d.qvel[ix.qvel[:, 1]] = self._vel0[:, 0] * np.sin(phi)
        d.qvel[ix.qvel[:, 2]] = self._vel0[:, 1]
        self.set_heading_coefficients(d)
        mujoco.mj_forward(m, d)
        return d

    def set_heading_coefficients(self, d: mujoco.MjData) -> None:
        """Write cos phi / r, sin phi / r (wheel tendons, eq. 4) and -sin phi, cos phi
        (lateral tendon) of every robot's current heading into ``model.wrap_prm``."""
        phi = d.qpos.take(self._yaw)
        write_heading_coefficients(self._wrap_prm, self.index.wrap, *cos_sin(phi), self._r)

    def robot_params(self, i: int) -> DiffDriveParams:
        """The paper's parameters of robot ``i`` (all robots are built from one model)."""
        if not 0 <= i < self.n:
            raise ConfigError(f"robot index {i} outside a team of {self.n}")
        return self.params

    def read(self) -> TeamState:
        """Pose of P0 (the hinge angle is the continuous heading), wheel speeds by eq. (4)
        (the wheel tendons' velocities), [v, w], and the velocity of P0 in the heading
        frame [forward, lateral, yaw rate]; the lateral part is the only slip this model has.
        New arrays: a state may be kept across ticks."""
        d = self.data
        pose = d.qpos[self.index.qpos]
        phi = pose[:, 2]
        vel, omega, body_vel = planar_rates(
            d.qvel, self.index.qvel, *cos_sin(phi), self._r, self._b
        )
        return TeamState(t=float(d.time), pose=pose, vel=vel, omega=omega, body_vel=body_vel)

    def advance(self, dt: float) -> StepReport:
        """``dt / timestep`` physics steps (dt a whole multiple), the heading coefficients
        rewritten before each."""
        m, d, nstep = self.model, self.data, self._steps(dt)
        with self._warnings() as raised:
            for _ in range(nstep):
                self.set_heading_coefficients(d)
                mujoco.mj_step(m, d)
        return self._report(raised)
