"""The scenario file format: nested pydantic models, one per YAML mapping.

Every level forbids unknown keys, is frozen, takes numbers strictly (a string is never a
number, ``true`` is never 1) and refuses nan / inf. Shapes and ranges live here; the
conditions that relate several fields (list lengths against ``team.count``, the paper's
(7), (9), (10), (22), (26)) are checked in :mod:`formation_ctrl.scenario.checks`, where the
error can name the exact YAML path. All quantities SI: m, s, rad, N m, Hz.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    Strict,
    ValidationInfo,
    field_validator,
)

from formation_ctrl.plants.registry import KINDS

MAX_ROBOTS = 10_000
MAX_HORIZON = 1e6  # s
MAX_LENGTH = 1e6  # m; any coordinate, radius or offset
MAX_GAIN = 1e12


def _printable(text: str) -> str:
    """A name is shown in terminals, the viewer and plots: no control characters."""
    if not text.isprintable():
        raise ValueError("must not hold control characters (ESC, BEL, newline, tab, NUL ...)")
    return text


Name = Annotated[str, Field(min_length=1, max_length=200), AfterValidator(_printable)]
"""A scenario's or a robot's name: 1-200 printable characters."""
Num = Annotated[float, Strict(), Field(allow_inf_nan=False)]
"""A finite number (an int is accepted, a string or a bool is not)."""
Coord = Annotated[Num, Field(ge=-MAX_LENGTH, le=MAX_LENGTH)]
Length = Annotated[Num, Field(gt=0.0, le=MAX_LENGTH)]
Gain = Annotated[Num, Field(gt=0.0, le=MAX_GAIN)]
Angle = Annotated[Num, Field(ge=-1e6, le=1e6)]
Speed = Annotated[Num, Field(gt=0.0, le=1e4)]
Count = Annotated[int, Strict(), Field(ge=1, le=MAX_ROBOTS)]
Vec2 = Annotated[list[Coord], Field(min_length=2, max_length=2)]
Vec8 = Annotated[list[Num], Field(min_length=8, max_length=8)]
Mat2 = Annotated[list[Vec2], Field(min_length=2, max_length=2)]
Mat8 = Annotated[list[Vec8], Field(min_length=8, max_length=8)]


class Node(BaseModel):
    """Base of every scenario mapping."""

    model_config = ConfigDict(
        extra="forbid", frozen=True, strict=True, allow_inf_nan=False, validate_default=True
    )


# --- layouts: initial positions and formation offsets ------------------------------------


class PaperRings(Node):
    """Section V: the first ``per_ring`` robots on a ring of ``outer_radius``, the rest on
    ``inner_radius``, at angles (i-1) 2 pi / per_ring from the y axis."""

    generator: Literal["paper_rings"]
    outer_radius: Length = 9.0
    inner_radius: Length = 5.0
    per_ring: Count = 6


class Polygon(Node):
    """A regular N-gon: radius [sin((i-1) 2 pi / N), cos((i-1) 2 pi / N)] + center (eq. 8 of
    Section V for the offsets)."""

    generator: Literal["polygon"]
    radius: Length
    center: Vec2 = [0.0, 0.0]


class Grid(Node):
    """Rows of ``columns`` robots, ``spacing`` apart in x and ``row_spacing`` in y, robot 0
    at ``origin``, filled row by row (x first)."""

    generator: Literal["grid"]
    columns: Count
    spacing: Length
    row_spacing: Length
    origin: Vec2 = [0.0, 0.0]


Generator = Annotated[PaperRings | Polygon | Grid, Field(discriminator="generator")]
Layout = Generator | Annotated[list[Vec2], Field(min_length=1, max_length=MAX_ROBOTS)]
"""Either a generator mapping or an explicit list of [x, y] per robot [m]."""


# --- the team -----------------------------------------------------------------------------


class Headings(Node):
    """Initial headings phi_i(t0) [rad] (derivation.md §3).

    ``drawn``: uniform in [0, 2 pi) from the scenario's seed, used as drawn (Section V);
    ``near_alpha_phi``: drawn the same way, then represented within pi of alpha_phi_i(t0);
    ``explicit``: ``values``, one per robot.
    """

    mode: Literal["drawn", "near_alpha_phi", "explicit"] = "drawn"
    values: Annotated[list[Angle], Field(min_length=1, max_length=MAX_ROBOTS)] | None = None


class ThetaHat0(Node):
    """theta_hat_i(t0): ``fraction`` x the true Theta of each robot's model, or explicit
    ``values`` (8 numbers for everyone, or one list of 8 per robot). Exactly one of them."""

    fraction: Annotated[Num, Field(ge=-1e6, le=1e6)] | None = None
    values: Vec8 | Annotated[list[Vec8], Field(min_length=1, max_length=MAX_ROBOTS)] | None = None


PerRobotLength = Length | Annotated[list[Length], Field(min_length=1, max_length=MAX_ROBOTS)]
ModelPath = Annotated[str, Field(min_length=1, max_length=4096)]


class Team(Node):
    """The robots. Scalars apply to every robot; lists give one value per robot.
    ``omega0: virtual`` starts every robot's wheels at its virtual controls
    (v, w) = (alpha_v_i, alpha_w_i) at t0 (computed by the runner from the initial pose)."""

    count: Annotated[int, Strict(), Field(ge=2, le=MAX_ROBOTS)]
    names: Annotated[list[Name], Field(min_length=1, max_length=MAX_ROBOTS)] | None = None
    model: ModelPath | Annotated[list[ModelPath], Field(min_length=1, max_length=MAX_ROBOTS)] = (
        "diffdrive/diffdrive.xml"
    )
    R_lo: PerRobotLength
    R_hi: PerRobotLength
    positions: Layout
    headings: Headings = Headings()
    omega0: (
        Vec2
        | Annotated[list[Vec2], Field(min_length=1, max_length=MAX_ROBOTS)]
        | Literal["virtual"]
    ) = [0.0, 0.0]
    theta_hat0: ThetaHat0 = ThetaHat0(fraction=0.5)


class Formation(Node):
    """The constant offsets l_i of eq. (8), world frame [m]."""

    offsets: Layout


# --- the common reference q_od (eq. 8-9) --------------------------------------------------


class Sinusoid(Node):
    """q_od(s) = [s, amplitude sin(wavenumber s)], s(t) = s0 + s_dot t (Section V)."""

    kind: Literal["sinusoid"]
    amplitude: Annotated[Num, Field(ge=-MAX_LENGTH, le=MAX_LENGTH)] = 10.0
    wavenumber: Annotated[Num, Field(ge=-1e3, le=1e3)] = 0.1
    s_dot: Annotated[Num, Field(ge=-1e4, le=1e4)] = 2.0
    s0: Coord = 0.0


class Line(Node):
    """q_od(t) = start + speed t [cos heading, sin heading]."""

    kind: Literal["line"]
    start: Vec2 = [0.0, 0.0]
    heading: Angle = 0.0
    speed: Annotated[Num, Field(ge=-1e4, le=1e4)]


class Circle(Node):
    """q_od(t) on a circle of ``radius`` about ``center`` at constant ``speed``, starting at
    polar angle ``phase0``, counter-clockwise if ``ccw``."""

    kind: Literal["circle"]
    center: Vec2 = [0.0, 0.0]
    radius: Length
    speed: Annotated[Num, Field(ge=-1e4, le=1e4)]
    phase0: Angle = 0.0
    ccw: Annotated[bool, Strict()] = True


class Waypoints(Node):
    """A C^4 quintic spline in time through ``waypoints`` [m], at mean ``speed`` [m/s] or
    taking ``duration`` [s] (exactly one); ``closed`` makes it periodic. An open curve
    ends at its last waypoint, so the horizon must not exceed its duration."""

    kind: Literal["waypoints"]
    waypoints: Annotated[list[Vec2], Field(min_length=2, max_length=100_000)]
    speed: Annotated[Num, Field(gt=0.0, le=1e4)] | None = None
    duration: Annotated[Num, Field(gt=0.0, le=MAX_HORIZON)] | None = None
    closed: Annotated[bool, Strict()] = False


Reference = Annotated[Sinusoid | Line | Circle | Waypoints, Field(discriminator="kind")]


# --- gains (eq. 22, 25, 26, 38, 46) --------------------------------------------------------

PairMatrix = Annotated[
    list[Annotated[list[Length], Field(min_length=1, max_length=MAX_ROBOTS)]],
    Field(min_length=1, max_length=MAX_ROBOTS),
]


class Gains(Node):
    """Control and update gains. ``L`` and ``Gamma``: a number (times the identity), the
    diagonal, or the full symmetric positive-definite matrix. ``a_ij``/``b_ij``: null for
    the defaults of Section V (R_lo_i + R_lo_j and min(R_hi_i, R_hi_j)), a number for every
    pair, or an N x N symmetric matrix [m]."""

    k0: Gain
    k: Gain | Annotated[list[Gain], Field(min_length=1, max_length=MAX_ROBOTS)]
    L: Gain | Annotated[list[Gain], Field(min_length=2, max_length=2)] | Mat2
    Gamma: Gain | Annotated[list[Gain], Field(min_length=8, max_length=8)] | Mat8
    psi: Literal["arctan", "tanh"] = "arctan"
    bump: Literal["polynomial", "smooth"] = "polynomial"
    p: Annotated[int, Strict(), Field(ge=1, le=50)] | None = None
    a_ij: Length | PairMatrix | None = None
    b_ij: Length | PairMatrix | None = None


# --- plant, adaptation, sensing, faults, recording ----------------------------------------


class MujocoSettings(Node):
    """MuJoCo physics: the model's timestep is replaced by ``timestep`` [s]."""

    timestep: Annotated[Num, Field(gt=0.0, le=1.0)] = 0.002


class PlanarSettings(Node):
    """The planar velocity-level MuJoCo model (:mod:`formation_ctrl.models.planar_model`) of the
    team's robot: physics step ``timestep`` [s] and ``lateral_damping`` [N s/m], the
    damping of the lateral velocity of P0 that stands for the wheels' no-slip constraint."""

    timestep: Annotated[Num, Field(gt=0.0, le=1.0)] = 0.002
    lateral_damping: Annotated[Num, Field(gt=0.0, le=1e12)] = 1e6


class IdealSettings(Node):
    """The ideal plant, eq. (5): ``continuous`` integrates the closed loop with the adaptive
    ``method`` (scipy solve_ivp) at ``rtol``/``atol``, ``max_step`` [s] (null: none);
    ``sampled`` holds each torque over a control period, RK4 in substeps <= ``substep`` [s]."""

    mode: Literal["continuous", "sampled"] = "continuous"
    method: Literal["DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA"] = "DOP853"
    rtol: Annotated[Num, Field(gt=0.0, lt=1.0)] = 1e-10
    atol: Annotated[Num, Field(gt=0.0, lt=1.0)] = 1e-10
    max_step: Annotated[Num, Field(gt=0.0, le=MAX_HORIZON)] | None = None
    substep: Annotated[Num, Field(gt=0.0, le=1.0)] = 1e-3


PlantKind = Literal[KINDS]
"""The plants a scenario can run on (``plant.kind``, ``--plant``): the plant registry's kinds."""


class Plant(Node):
    """Which plant runs (``kind``) and the settings of each (both kept, so that a
    ``--plant`` override finds its settings)."""

    kind: PlantKind = "mujoco"
    mujoco: MujocoSettings = MujocoSettings()
    ideal: IdealSettings = IdealSettings()
    mujoco_planar: PlanarSettings = PlanarSettings()


# --- world: obstacles, walls, arena, floor (docs/worlds.md) --------------------------------

Size2 = Annotated[list[Length], Field(min_length=2, max_length=2)]


class BoxObstacle(Node):
    """A box standing on the floor: ``center`` [m], ``size`` full side lengths [m] along its
    own axes, turned by ``yaw`` [rad] counter-clockwise."""

    shape: Literal["box"]
    center: Vec2
    size: Size2
    yaw: Angle = 0.0


class CylinderObstacle(Node):
    """An upright cylinder: ``center`` [m], ``radius`` [m]."""

    shape: Literal["cylinder"]
    center: Vec2
    radius: Length


class WallObstacle(Node):
    """A wall along the polyline ``points`` [m] (one straight piece per pair of points),
    ``thickness`` [m] across it."""

    shape: Literal["wall"]
    points: Annotated[list[Vec2], Field(min_length=2, max_length=100_000)]
    thickness: Length


Obstacle = Annotated[BoxObstacle | CylinderObstacle | WallObstacle, Field(discriminator="shape")]


class Arena(Node):
    """The rectangle [min, max] [m] the team stays in: four walls just outside it."""

    min: Vec2
    max: Vec2


class Floor(Node):
    """The floor of the MuJoCo contact plant: its ``friction`` coefficient (sliding)."""

    friction: Annotated[Num, Field(gt=0.0, le=1e3)]


class World(Node):
    """Static obstacles, an arena, the floor, and the user's own MJCF file of static
    geometry (``include``, relative to the scenario file). Left out: an empty plane."""

    obstacles: Annotated[list[Obstacle], Field(max_length=100_000)] = []
    arena: Arena | None = None
    floor: Floor | None = None
    include: ModelPath | None = None


class Projection(Node):
    """Bounds of a projection of theta_hat (element-wise, 8 numbers each)."""

    lower: Vec8
    upper: Vec8


class Adaptation(Node):
    """The update law (eq. 46): ``enabled: false`` freezes theta_hat at theta_hat0 (with
    ``team.theta_hat0.fraction: 1`` the control experiment of derivation.md §8).
    ``freeze_while_saturated`` and ``projection`` are robustness options, off by default."""

    enabled: Annotated[bool, Strict()] = True
    freeze_while_saturated: Annotated[bool, Strict()] = False
    projection: Projection | None = None


class Sensing(Node):
    """Imperfect sensing and messaging, all off by default: Gaussian noise of standard
    deviation ``position_sigma`` [m] / ``heading_sigma`` [rad] on what a robot hears,
    messages ``delay_ticks`` control ticks old, each lost with ``loss_probability``."""

    position_sigma: Annotated[Num, Field(ge=0.0, le=MAX_LENGTH)] = 0.0
    heading_sigma: Annotated[Num, Field(ge=0.0, le=1e3)] = 0.0
    delay_ticks: Annotated[int, Strict(), Field(ge=0, le=1_000_000)] = 0
    loss_probability: Annotated[Num, Field(ge=0.0, lt=1.0)] = 0.0


Policy = Literal["stop", "record"]
_ONLY_STOP = {
    "nan": "a non-finite state or torque leaves nothing to integrate from",
    "process_death": "a controller that died or hung leaves its robot without torques",
    "signal": "SIGINT / SIGTERM ask the run to end",
}


class Faults(Node):
    """What a run does on each event: ``stop`` ends it at that tick (recorded, with the
    reason as an event), ``record`` logs an event when the fault starts (a pair entering a
    violation or contact, a new MuJoCo warning), counts it and goes on.

    ``nan`` (a non-finite state or torque), ``process_death`` (a controller process that
    died, hung or raised, in ``--processes`` mode) and ``signal`` (SIGINT / SIGTERM) can
    only ``stop``: there is no run to go on with. ``instability`` (a MuJoCo warning),
    ``safety_violation`` (two safety discs overlap: ||q_ij|| < R_lo_i + R_lo_j, eq. 7) and
    ``contact`` (two robots' bodies touch in MuJoCo) and ``obstacle_contact`` (a robot's
    body touches an obstacle of ``world``) may do either.
    """

    nan: Literal["stop"] = "stop"
    instability: Policy = "stop"
    process_death: Literal["stop"] = "stop"
    signal: Literal["stop"] = "stop"
    safety_violation: Policy = "record"
    contact: Policy = "record"
    obstacle_contact: Policy = "record"

    @field_validator("nan", "process_death", "signal", mode="before")
    @classmethod
    def _only_stop(cls, value: object, info: ValidationInfo) -> object:
        if value == "record":
            raise ValueError(f"must be 'stop' ({_ONLY_STOP[info.field_name]})")
        return value


class Record(Node):
    """What goes into the recording: ``rate`` [Hz] of logged samples and ``trail_length``
    [s] of path shown behind each robot (and the reference) in the viewer. Every series
    is always recorded (``inspect``, ``plot`` and the viewer's layout read them all)."""

    rate: Annotated[Num, Field(gt=0.0, le=1e6)] = 50.0
    trail_length: Annotated[Num, Field(ge=0.0, le=MAX_HORIZON)] = 10.0


class Controller(Node):
    """The robots' controller (docs/controllers.md): ``kind`` a registered kind
    (``formation-ctrl controllers`` lists them; default ``do2008``, the paper's law, whose
    gains are the ``gains`` section), or ``python`` with ``entry`` ``"file.py:Class"``
    (relative to the scenario's folder) or ``"package.module:Class"``; ``params`` what
    every robot's controller is built with (do2008: ``backend: compiled | numpy``)."""

    kind: Annotated[str, Field(min_length=1, max_length=200)] = "do2008"
    entry: Annotated[str, Field(min_length=1, max_length=1000)] | None = None
    params: dict[str, Any] = {}


class NominalModel(Node):
    """The robot model the torque-level safety filter assumes (eq. 3-6 of [Do2008]), as
    nominal values stated by the scenario (e.g. a datasheet's): masses [kg], inertias
    [kg m^2], ``a`` [m] and the wheels' damping [N m s/rad]. r and b are the robot's known
    dimensions. Each defaults to the paper's Section V robot (docs/safety.md), never to
    the plant's model."""

    a: Annotated[Num, Field(ge=0.0, le=MAX_LENGTH)] = 0.3
    m_c: Annotated[Num, Field(gt=0.0, le=1e9)] = 30.0
    m_w: Annotated[Num, Field(ge=0.0, le=1e9)] = 1.0
    I_c: Annotated[Num, Field(gt=0.0, le=1e9)] = 15.625
    I_w: Annotated[Num, Field(ge=0.0, le=1e9)] = 0.005
    I_m: Annotated[Num, Field(ge=0.0, le=1e9)] = 0.0025
    d11: Annotated[Num, Field(ge=0.0, le=1e9)] = 10.0
    d22: Annotated[Num, Field(ge=0.0, le=1e9)] = 10.0


class SafetyFilter(Node):
    """The barrier safety filter wrapped around the run's controller (docs/safety.md):
    ``gamma`` [1/s] the class-K gain (``BarrierParams.barrier_gain``), ``margin`` [m] added
    to the safety radii, ``level`` ``torque`` (level 2, on the wheel torques every
    controller returns), ``velocity`` (level 1, on the command [v, w] of a controller with
    the velocity face, ``controllers.base.VelocityCommand``) or ``auto`` (velocity where
    the controller has that face, else torque; resolved on load),
    ``projection_distance`` [m] of the point ahead, ``wheel_force_limit`` [N] the optional
    traction bound, ``nominal`` the model level 2 assumes."""

    kind: Literal["barrier"]
    gamma: Gain = 1.0
    margin: Annotated[Num, Field(ge=0.0, le=MAX_LENGTH)] = 0.1
    level: Literal["torque", "velocity", "auto"] = "auto"
    projection_distance: Length = 0.1
    wheel_force_limit: Gain | None = None
    nominal: NominalModel = NominalModel()


class ScenarioSpec(Node):
    """A whole scenario file."""

    name: Name
    description: Annotated[str, Field(max_length=10_000)] = ""
    seed: Annotated[int, Strict(), Field(ge=0, le=2**63 - 1)] = 0
    horizon: Annotated[Num, Field(gt=0.0, le=MAX_HORIZON)]
    team: Team
    formation: Formation
    reference: Reference
    gains: Gains | None = None
    controller: Controller = Controller()
    plant: Plant = Plant()
    world: World | None = None
    safety_filter: SafetyFilter | None = None
    control_dt: Annotated[Num, Field(gt=0.0, le=10.0)] | None = None
    torque_limit: Annotated[Num, Field(gt=0.0, le=1e12)] | Literal["model"] | None = "model"
    adaptation: Adaptation = Adaptation()
    sensing: Sensing = Sensing()
    faults: Faults = Faults()
    record: Record = Record()
