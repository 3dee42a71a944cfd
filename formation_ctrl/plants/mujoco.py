"""The MuJoCo plant: N copies of one robot model (an MJCF or URDF file, or an MjSpec; by
default ``models/diffdrive``) on one floor, driven by wheel torques.

The world is built with :class:`mujoco.MjSpec`: every robot's elements carry the name prefix
``robot_00/``, ``robot_01/``, … (more digits from N > 100). Attaching the robot once per
robot costs O(N^2) (each attach scans the growing parent); here robots are attached in a
decimal tree — ten robots into a spec with prefixes ``0/`` … ``9/``, ten such specs into
the next with prefixes ``0`` … ``9``, … and ``robot_`` on top — so every name is still
``robot_<index>/<element>`` and the build is O(N log N). Compiling itself grows faster
than linearly in MuJoCo 4 (see the model README for the times measured).

Robots have free joints, so the initial poses live in ``qpos0`` (a reset puts them back).
Read/apply/advance use index arrays computed once and the compiled loops of
:mod:`formation_ctrl.plants.compiled` (bit for bit the numpy formulas): per call at N = 10,
read ~5-10 us, advance ~15 us besides ``mj_step`` (CPU, 2-core machine under load).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from formation_ctrl.errors import ConfigError, ModelError
from formation_ctrl.models.loader import read_robot_spec
from formation_ctrl.models.mjcf_xml import params_from_model
from formation_ctrl.params import DiffDriveParams
from formation_ctrl.plants.base import Plant, StepReport, TeamState, scenario_world
from formation_ctrl.plants.compiled import (
    contact_state,
    cos_sin,
    free_heading,
    touching_pairs,
)
from formation_ctrl.plants.ideal import omega_from_varpi, team_pairs, team_pose0, varpi_from_omega
from formation_ctrl.plants.memory import compile_world, new_data
from formation_ctrl.world import StaticWorld
from formation_ctrl.world.mujoco import add_obstacles, geom_obstacles, obstacle_pairs

if TYPE_CHECKING:
    from formation_ctrl.scenario.resolve import ResolvedScenario

MODEL_DIR = Path(__file__).resolve().parents[2] / "models" / "diffdrive"
DEFAULT_MODEL = MODEL_DIR / "diffdrive.xml"
"""The robot of Section V of [Do2008] in MJCF."""

CHASSIS, RIGHT_WHEEL, LEFT_WHEEL = "chassis", "right_wheel", "left_wheel"
RIGHT_JOINT, LEFT_JOINT = "right_wheel_joint", "left_wheel_joint"
INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "discrete": mujoco.mjtIntegrator.mjINT_DISCRETE,
}
_OPTION_FIELDS = (
    "timestep",
    "gravity",
    "wind",
    "magnetic",
    "density",
    "viscosity",
    "impratio",
    "o_margin",
    "o_solref",
    "o_solimp",
    "o_friction",
    "integrator",
    "cone",
    "jacobian",
    "solver",
    "iterations",
    "tolerance",
    "ls_iterations",
    "ls_tolerance",
    "noslip_iterations",
    "noslip_tolerance",
    "ccd_iterations",
    "ccd_tolerance",
    "disableflags",
    "enableflags",
)
_WARNING_NAMES = tuple(mujoco.mjtWarning(i).name for i in range(mujoco.mjtWarning.mjNWARNING))


def robot_prefix(i: int, n: int) -> str:
    """The name prefix of robot ``i`` in a team of ``n``: ``robot_07/`` (≥ 2 digits)."""
    return f"robot_{i:0{_digits(n)}d}/"


def _digits(n: int) -> int:
    return max(2, len(str(n - 1)))


RobotModel = str | Path | mujoco.MjSpec
"""A robot model: an MJCF (``.xml``/``.mjcf``) or URDF file, or an MjSpec of one robot."""


def load_robot_spec(model: RobotModel = DEFAULT_MODEL) -> mujoco.MjSpec:
    """The robot as a spec of its own, without keyframes (a world has its own initial state).

    A URDF is imported and built by :func:`formation_ctrl.models.loader.read_robot_spec`, so
    no MJCF needs writing by hand; a given MjSpec is copied, never changed.
    """
    if isinstance(model, mujoco.MjSpec):
        spec, source = model.copy(), f"spec '{model.modelname}'"
    else:
        spec, source = read_robot_spec(model), str(model)
    for key in list(spec.keys):
        spec.delete(key)
    spec.nkey = 0  # a <size nkey> would conflict with the world's on every attach
    names = {b.name for b in spec.bodies} | {j.name for j in spec.joints}
    missing = {CHASSIS, RIGHT_WHEEL, LEFT_WHEEL, RIGHT_JOINT, LEFT_JOINT} - names
    if missing:
        raise ModelError(f"{source}: a diff-drive robot needs bodies/joints {sorted(missing)}")
    return spec


def _empty_like(robot: mujoco.MjSpec) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.copy_during_attach = True
    for name in _OPTION_FIELDS:
        setattr(spec.option, name, getattr(robot.option, name))
    spec.compiler.autolimits = robot.compiler.autolimits
    return spec


def _attach_tree(robot: mujoco.MjSpec, n: int, width: int, cache: dict) -> mujoco.MjSpec:
    """A spec holding robots 0..n-1 with names ``<index, width digits>/<name>``."""
    key = (n, width)
    if key in cache:
        return cache[key]
    spec = _empty_like(robot)
    if width == 1:
        for i in range(n):
            spec.attach(robot, frame=spec.worldbody.add_frame(), prefix=f"{i}/")
    else:
        block = 10 ** (width - 1)
        for lead in range(math.ceil(n / block)):
            child = _attach_tree(robot, min(block, n - lead * block), width - 1, cache)
            spec.attach(child, frame=spec.worldbody.add_frame(), prefix=f"{lead}")
    cache[key] = spec
    return spec


def empty_world(robot: mujoco.MjSpec, n: int) -> mujoco.MjSpec:
    """An empty world for ``n`` copies of ``robot``, with the robot's options and compiler."""
    if n < 1:
        raise ConfigError(f"a team needs at least one robot, got n = {n}")
    world = _empty_like(robot)
    world.modelname = f"{robot.modelname} x {n}"
    return world


def attach_team(world: mujoco.MjSpec, robot: mujoco.MjSpec, n: int) -> None:
    """Attach ``n`` copies of ``robot`` to ``world``, named ``robot_<i>/…``, in O(N log N)
    (the decimal tree of the module docstring)."""
    team = _attach_tree(robot, n, _digits(n), {})
    world.attach(team, frame=world.worldbody.add_frame(), prefix="robot_")


def build_world(
    n: int, model: RobotModel = DEFAULT_MODEL, obstacles: StaticWorld | None = None
) -> mujoco.MjSpec:
    """One world of ``n`` robots named ``robot_<i>/…`` on a floor (contype 0, conaffinity 1),
    with the static geoms of ``obstacles`` (:func:`formation_ctrl.world.mujoco.add_obstacles`)."""
    robot = load_robot_spec(model)
    world = empty_world(robot, n)
    world.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 0.05],
        contype=0,
        conaffinity=1,
        rgba=[0.25, 0.35, 0.45, 1.0],
    )
    world.worldbody.add_light(name="sun", pos=[0.0, 0.0, 20.0], dir=[0.0, 0.0, -1.0])
    if obstacles is not None:
        add_obstacles(world, obstacles)
    attach_team(world, robot, n)
    return world


def set_floor_friction(model: mujoco.MjModel, geom_robot: np.ndarray, friction: float) -> None:
    """Sliding friction ``friction`` of every wheel-floor contact: MuJoCo takes a contact's
    friction from the geom of higher priority, the wheels (``priority 1``) in ``models/``,
    so it is set on the robot geoms that touch the floor with friction (contype bit 1,
    condim > 1), and on the floor."""
    wheels = (geom_robot >= 0) & ((model.geom_contype & 1) > 0) & (model.geom_condim > 1)
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    model.geom_friction[wheels, 0] = friction
    model.geom_friction[floor, 0] = friction


def robot_params(model: mujoco.MjModel, prefix: str = "") -> DiffDriveParams:
    """The paper's parameters of one robot read back from a compiled model (the robot named
    ``prefix``) by the package's one reader,
    :func:`formation_ctrl.models.mjcf_xml.params_from_model`."""
    return params_from_model(model, prefix, source=f"robot '{prefix}'" if prefix else "robot")


@dataclass(frozen=True)
class TeamIndex:
    """Addresses of every robot's elements in the compiled world, each (N,) or (N, 2)."""

    qpos: np.ndarray  # free-joint qpos address: x y z qw qx qy qz
    qvel: np.ndarray  # free-joint dof address: vx vy vz (world) wx wy wz (body)
    wheel_qpos: np.ndarray  # (N, 2) right, left
    wheel_qvel: np.ndarray  # (N, 2)
    ctrl: np.ndarray  # (N, 2) actuator of the right and left wheel
    chassis: np.ndarray  # body ids
    geom_robot: np.ndarray  # (ngeom,) robot index of every geom, -1 for the world's

    @classmethod
    def of(cls, model: mujoco.MjModel, n: int) -> TeamIndex:
        def ids(obj: mujoco.mjtObj, name: str) -> np.ndarray:
            return team_ids(model, n, obj, name)

        J, A, B = mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_ACTUATOR, mujoco.mjtObj.mjOBJ_BODY
        chassis = ids(B, CHASSIS)
        free = model.body_jntadr[chassis]
        if np.any(model.jnt_type[free] != mujoco.mjtJoint.mjJNT_FREE):
            raise ModelError("the chassis of a robot must have a free joint")
        wheels = np.stack([ids(J, RIGHT_JOINT), ids(J, LEFT_JOINT)], axis=1)
        acts = np.stack([ids(A, RIGHT_WHEEL), ids(A, LEFT_WHEEL)], axis=1)
        if np.any(model.actuator_trnid[acts, 0] != wheels):
            raise ModelError("actuators right_wheel/left_wheel must drive the wheel joints")
        return cls(
            qpos=model.jnt_qposadr[free],
            qvel=model.jnt_dofadr[free],
            wheel_qpos=model.jnt_qposadr[wheels],
            wheel_qvel=model.jnt_dofadr[wheels],
            ctrl=acts,
            chassis=chassis,
            geom_robot=geom_robots(model, chassis),
        )


def team_ids(model: mujoco.MjModel, n: int, obj: mujoco.mjtObj, name: str) -> np.ndarray:
    """(N,) ids of the element ``robot_<i>/<name>`` of type ``obj`` of every robot."""
    out = np.array([mujoco.mj_name2id(model, obj, robot_prefix(i, n) + name) for i in range(n)])
    if np.any(out < 0):
        raise ModelError(f"robot {int(np.argmax(out < 0))} has no {obj.name} {name!r}")
    return out


def geom_robots(model: mujoco.MjModel, roots: np.ndarray) -> np.ndarray:
    """(ngeom,) robot index of every geom, -1 for the world's; ``roots``: (N,) the body id of
    each robot's top body (its chassis)."""
    robot_of_root = np.full(model.nbody, -1)
    robot_of_root[roots] = np.arange(roots.shape[0])
    return robot_of_root[model.body_rootid][model.geom_bodyid]


def robot_pairs(geom_robot: np.ndarray, data: mujoco.MjData, n: int) -> np.ndarray:
    """(K, 2) robot index pairs (i < j) of a team of ``n`` whose geoms touch in ``data``
    now, each pair once (sorted); ``geom_robot`` as from :func:`geom_robots`."""
    if data.ncon == 0:
        return np.zeros((0, 2), dtype=np.int64)
    return touching_pairs(geom_robot, data.contact.geom, n)


def set_ctrl_limit(model: mujoco.MjModel, actuators: np.ndarray, limit: float) -> None:
    """Clamp the controls of ``actuators`` to [-limit, limit] (``math.inf``: no clamp)."""
    if not limit > 0.0:
        raise ConfigError(f"torque_limit must be positive, got {limit}")
    acts = actuators.ravel()
    model.actuator_ctrllimited[acts] = 0 if math.isinf(limit) else 1
    model.actuator_ctrlrange[acts] = [-limit, limit] if math.isfinite(limit) else 0.0


def whole_steps(dt: float, timestep: float) -> int:
    """The number of physics steps in ``dt`` [s]; ConfigError unless a whole multiple."""
    nstep = round(dt / timestep)
    if nstep < 1 or abs(nstep * timestep - dt) > 1e-9 * max(1.0, dt):
        raise ConfigError(f"dt = {dt} s is not a whole multiple of the timestep {timestep} s")
    return nstep


class WarningsRaised:
    """A context that collects the names of the MuJoCo warnings raised in ``data`` inside
    the block (into the list it yields, filled on exit). MuJoCo would print them and write
    MUJOCO_LOG.TXT into the current folder; they are reported through ``d.warning``
    instead (the handler is restored at once). One instance may be entered again and again
    (a new list each time): it keeps a view of ``data``'s warning counters."""

    __slots__ = ("_before", "_counts", "_previous", "data", "raised")

    def __init__(self, data: mujoco.MjData) -> None:
        self.data = data
        self._counts = data.warning.number  # a view: it follows the counters
        self.raised: list[str] = []

    def __enter__(self) -> list[str]:
        self.raised = []
        self._before = self._counts.tolist()
        self._previous = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(_discard)
        return self.raised

    def __exit__(self, *exc: object) -> None:
        mujoco.set_mju_user_warning(self._previous)
        after = self._counts.tolist()
        if after != self._before:
            counts = zip(_WARNING_NAMES, after, self._before, strict=True)
            self.raised.extend(name for name, now, before in counts if now > before)


def _discard(_message: str) -> None:
    """A MuJoCo warning handler that drops the text (the counters in ``d.warning`` stay)."""


def team_model_path(sc: ResolvedScenario) -> RobotModel:
    """The one robot model of the team of ``sc`` (one MuJoCo world holds one robot model);
    ConfigError if the team mixes models."""
    if len(set(sc.model_paths)) != 1:
        raise ConfigError(f"{sc.source}: team.model: one model for the whole team on MuJoCo")
    return sc.model_paths[0]


class WorldPlant(Plant):
    """What the MuJoCo plants share: a compiled ``model``, its ``data``, the team's
    ``index`` (with ``chassis`` ids), and per-period step counting and warning watching.
    A subclass sets ``model``, ``data`` and ``index``, then calls :meth:`_ready`."""

    model: mujoco.MjModel
    data: mujoco.MjData

    @property
    def n(self) -> int:
        return self.index.chassis.shape[0]

    @property
    def t(self) -> float:
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        return float(self.model.opt.timestep)

    def robot_geoms(self, i: int) -> np.ndarray:
        """Geom ids of robot ``i``."""
        return np.flatnonzero(self.index.geom_robot == i)

    def apply(self, tau: np.ndarray) -> None:
        """Wheel torques (N, 2) [N m], [right, left], held until the next call."""
        self.data.ctrl[self.index.ctrl] = team_pairs(tau, self._n, "tau")

    def robot_contacts(self) -> np.ndarray:
        """(K, 2) robot index pairs (i < j) whose geoms touch now, each pair once."""
        return robot_pairs(self.index.geom_robot, self.data, self._n)

    def obstacle_contacts(self) -> np.ndarray:
        """(K, 2) [robot, obstacle id] pairs whose geoms touch now, sorted, each once."""
        if self._geom_obstacle is None:
            return np.zeros((0, 2), dtype=np.int64)
        return obstacle_pairs(self.index.geom_robot, self._geom_obstacle, self.data)

    def _report(self, warnings: list[str]) -> StepReport:
        """What the period that just ended holds: contacts and ``warnings``."""
        return StepReport(
            contacts=self.robot_contacts(),
            obstacle_contacts=self.obstacle_contacts(),
            warnings=tuple(warnings),
        )

    def _ready(self) -> None:
        """What every tick uses, set once ``model``, ``data`` and ``index`` exist."""
        self._n = self.n
        self._opt = self.model.opt  # a view: follows a changed timestep
        self._nstep, self._steps_of = 0, (None, None)  # steps of (dt, timestep)
        self._watch = WarningsRaised(self.data)
        obstacles = geom_obstacles(self.model)
        self._geom_obstacle = obstacles if np.any(obstacles >= 0) else None

    def _steps(self, dt: float) -> int:
        """Physics steps in ``dt`` (:func:`whole_steps`), recomputed only when dt or the
        timestep changed."""
        timestep = self._opt.timestep
        if (dt, timestep) != self._steps_of:
            self._nstep, self._steps_of = whole_steps(dt, timestep), (dt, timestep)
        return self._nstep

    def _warnings(self) -> WarningsRaised:
        """The warning watch of the current ``data`` (a new one if ``data`` was replaced)."""
        if self._watch.data is not self.data:
            self._watch = WarningsRaised(self.data)
        return self._watch


class MujocoPlant(WorldPlant):
    """N robots of ``model_path`` in one MuJoCo world: a :class:`~formation_ctrl.plants.base.Plant`.

    ``model_path`` is an MJCF or URDF file or an MjSpec of one robot (:data:`RobotModel`).

    ``pose0`` (N, 3) [x, y, phi] of P0; initial speeds as ``omega0`` (wheel speeds) or
    ``vel0`` ([v, w]), the chassis given the matching rolling velocity. Options override
    the model's ``timestep`` [s], ``integrator`` (one of :data:`INTEGRATORS`) and the
    wheel ``torque_limit`` [N m] (``math.inf``: unlimited). ``world``: static obstacles
    built into the world (their contacts with robot hulls in each step's report) and the
    floor's friction (:func:`set_floor_friction`). ``heading`` (N,): the unwrapped heading
    [rad] that :meth:`read` reports, moved on by :meth:`advance` (and by whoever steps
    ``data`` otherwise, :mod:`formation_ctrl.runner.fast_loop`).
    """

    def __init__(
        self,
        pose0: np.ndarray,
        omega0: np.ndarray | None = None,
        vel0: np.ndarray | None = None,
        model_path: RobotModel = DEFAULT_MODEL,
        t0: float = 0.0,
        timestep: float | None = None,
        integrator: str | None = None,
        torque_limit: float | None = None,
        world: StaticWorld | None = None,
    ) -> None:
        pose0 = team_pose0(pose0)
        n = pose0.shape[0]
        self.spec = build_world(n, model_path, world)
        self.model = compile_world(
            self.spec, n, lambda k: build_world(k, model_path, world), f"MuJoCo world of {n} robots"
        )
        m = self.model
        if timestep is not None:
            if not timestep > 0.0:
                raise ConfigError(f"timestep must be positive, got {timestep}")
            m.opt.timestep = timestep
        if integrator is not None:
            if integrator.lower() not in INTEGRATORS:
                raise ConfigError(
                    f"unknown integrator {integrator!r}; valid: {sorted(INTEGRATORS)}"
                )
            m.opt.integrator = INTEGRATORS[integrator.lower()]
        self.index = TeamIndex.of(m, n)
        if world is not None and world.friction is not None:
            set_floor_friction(m, self.index.geom_robot, world.friction)
        if torque_limit is not None:
            self.set_torque_limit(torque_limit)
        self.params = robot_params(m, robot_prefix(0, n))
        self._r, self._b = self.params.r, self.params.b
        ix = self.index
        m.qpos0[ix.qpos] = pose0[:, 0]
        m.qpos0[ix.qpos + 1] = pose0[:, 1]
        m.qpos0[ix.qpos + 3] = np.cos(0.5 * pose0[:, 2])
        m.qpos0[ix.qpos + 4] = 0.0
        m.qpos0[ix.qpos + 5] = 0.0
        m.qpos0[ix.qpos + 6] = np.sin(0.5 * pose0[:, 2])
        if omega0 is not None and vel0 is not None:
            raise ConfigError("give either omega0 (wheel speeds) or vel0 ([v, w]), not both")
        if omega0 is not None:
            self._omega0 = team_pairs(omega0, n, "omega0")
        elif vel0 is not None:
            self._omega0 = omega_from_varpi(team_pairs(vel0, n, "vel0"), self._r, self._b)
        else:
            self._omega0 = np.zeros((n, 2))
        self._rows = np.column_stack((ix.qpos, ix.qvel, ix.wheel_qvel))  # read(): (N, 4)
        self._phi0 = pose0[:, 2].copy()
        self._t0 = float(t0)
        self.data = self.initial_data()
        self._ready()
        self.heading = self._phi0.copy()

    @classmethod
    def from_scenario(cls, sc: ResolvedScenario, pose0: np.ndarray) -> MujocoPlant:
        """The team's one model at ``plant.mujoco.timestep``, its actuators unclamped (the
        runner applies the torque limit)."""
        return cls(
            pose0,
            omega0=sc.omega0,
            model_path=team_model_path(sc),
            timestep=sc.plant_settings.timestep,
            torque_limit=math.inf,
            world=scenario_world(sc),
        )

    def set_torque_limit(self, limit: float) -> None:
        """Clamp every wheel torque to [-limit, limit] N m (``math.inf``: no clamp)."""
        set_ctrl_limit(self.model, self.index.ctrl, limit)

    def initial_data(self) -> mujoco.MjData:
        """A fresh MjData at the initial poses and speeds, rolling without slip (e.g. to
        replay torques with bare ``mj_step`` for timing)."""
        m, ix = self.model, self.index
        d = new_data(m, f"MuJoCo world of {self.n} robots")
        d.time = self._t0
        varpi = varpi_from_omega(self._omega0, self._r, self._b)
        d.qvel[ix.qvel] = varpi[:, 0] * np.cos(self._phi0)
        d.qvel[ix.qvel + 1] = varpi[:, 0] * np.sin(self._phi0)
        d.qvel[ix.qvel + 5] = varpi[:, 1]
        d.qvel[ix.wheel_qvel] = self._omega0
        mujoco.mj_forward(m, d)
        return d

    def robot_params(self, i: int) -> DiffDriveParams:
        """The paper's parameters of robot ``i`` as compiled (see :func:`robot_params`)."""
        return robot_params(self.model, robot_prefix(i, self.n))

    def read(self) -> TeamState:
        """Pose of P0 with unwrapped heading, wheel speeds, [v, w] by eq. (4) of [Do2008],
        and the chassis' own velocity at P0 in its heading frame [forward, lateral, yaw rate]
        (new arrays: a state may be kept across ticks)."""
        d, phi = self.data, self.heading
        pose, vel, omega, body_vel = contact_state(
            d.qpos, d.qvel, self._rows, phi, *cos_sin(phi), self._r, self._b
        )
        return TeamState(t=float(d.time), pose=pose, vel=vel, omega=omega, body_vel=body_vel)

    def advance(self, dt: float) -> StepReport:
        """``dt / timestep`` physics steps in one ``mj_step`` call (dt a whole multiple).

        The heading is unwrapped against the previous call, so a robot must turn by less
        than pi within one ``dt`` (|w| < pi / dt, e.g. 314 rad/s at dt = 10 ms).
        """
        m, d, nstep = self.model, self.data, self._steps(dt)
        with self._warnings() as raised:
            mujoco.mj_step(m, d, nstep)
        self.heading = free_heading(self.heading, d.qpos, self.index.qpos)
        return self._report(raised)
