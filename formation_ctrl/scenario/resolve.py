"""A validated scenario and its resolved form: the numpy arrays and objects a run consumes."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import get_args

import numpy as np

from formation_ctrl.control.gains import Gains, RobotDims
from formation_ctrl.control.psi import make_psi
from formation_ctrl.controllers.base import RobotInfo, VelocityCommand
from formation_ctrl.controllers.registry import PYTHON, ControllerRef, ControllerSetup
from formation_ctrl.deviations import AdaptationOptions
from formation_ctrl.errors import ConfigError
from formation_ctrl.params import DiffDriveParams
from formation_ctrl.reference import make_reference
from formation_ctrl.scenario import checks, expand
from formation_ctrl.scenario.errors import ScenarioError, show
from formation_ctrl.scenario.model_info import ModelInfo, model_kind, read_model, resolve_model_path
from formation_ctrl.scenario.schema import (
    MAX_HORIZON,
    Adaptation,
    Faults,
    IdealSettings,
    MujocoSettings,
    PlanarSettings,
    PlantKind,
    Record,
    SafetyFilter,
    ScenarioSpec,
    Sensing,
)
from formation_ctrl.scenario.world import resolve_world
from formation_ctrl.world import StaticWorld

PLANT_KINDS: tuple[str, ...] = get_args(PlantKind)


@dataclass(frozen=True)
class ResolvedScenario:
    """Everything a run needs, robot on axis 0, SI units.

    ``params`` are the true physical parameters read from each robot's model: only the
    plant may use them; the controller sees ``dims`` and ``theta_hat0`` (Assumption 1.3).
    ``control_dt`` is None for continuous-time control (ideal plant, mode continuous).
    ``torque_limit`` [N m] per wheel, None for unlimited. ``headings_mode`` says whether
    the runner must represent pose0[:, 2] within pi of alpha_phi(t0) (``near_alpha_phi``).
    ``omega0`` (N, 2) initial wheel speeds [rad/s]; None for ``team.omega0: virtual`` (the
    runner sets them from the virtual controls at t0, :mod:`formation_ctrl.runner.start`).
    ``controller`` what the robots' controllers are built from (their class, params and
    :class:`~formation_ctrl.controllers.RobotInfo`); ``gains`` the paper's law's, None for
    another controller kind (whose gain conditions are not the paper's).
    ``safety_filter`` the barrier filter wrapped around the controller (None: none;
    docs/safety.md).
    ``world`` the static obstacles (:mod:`formation_ctrl.scenario.world`; empty without a
    ``world:`` section) and ``hull`` (k, 3) the discs covering the team's robot hull in its
    chassis frame, for the ideal plant's geometric contacts.
    """

    name: str
    source: str
    text: str
    n: int
    names: tuple[str, ...]
    model_paths: tuple[Path, ...]
    params: tuple[DiffDriveParams, ...]
    pose0: np.ndarray
    omega0: np.ndarray | None
    offsets: np.ndarray
    R_lo: np.ndarray
    R_hi: np.ndarray
    a_ij: np.ndarray
    b_ij: np.ndarray
    theta_true: np.ndarray
    theta_hat0: np.ndarray
    headings_mode: str
    reference: object
    u_od_bounds: tuple[float, float]
    gains: Gains | None
    dims: RobotDims
    plant: PlantKind
    plant_settings: MujocoSettings | IdealSettings | PlanarSettings
    control_dt: float | None
    torque_limit: float | None
    horizon: float
    seed: int
    adaptation: Adaptation
    sensing: Sensing
    faults: Faults
    record: Record
    controller: ControllerSetup
    world: StaticWorld = field(default_factory=StaticWorld)
    safety_filter: SafetyFilter | None = None
    hull: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def paper_law(self) -> bool:
        """Whether the controller is the paper's law (``kind: do2008``)."""
        return self.controller.ref.kind == PAPER_KIND


PAPER_KIND = "do2008"
_DO2008_PARAMS = {"backend": ("compiled", "numpy")}
"""What a scenario's ``controller.params`` may hold for do2008 (its gains are ``gains``)."""


_REF_MESSAGE = re.compile(r"^\w+\.(\w+): (.*?)(?:, got .*)?$")


def _reference(spec: ScenarioSpec, horizon: float, source: str) -> tuple[object, float, float]:
    """The reference object of eq. (8) and u_od's bounds on [0, horizon], conditions (9)."""
    params = spec.reference.model_dump(exclude={"kind"})
    try:
        curve = make_reference(spec.reference.kind, **params)
        u_min, u_max = curve.u_od_bounds(0.0, horizon)
    except (ConfigError, ValueError) as err:
        text = " ".join(str(err).split())
        match = _REF_MESSAGE.match(text)
        if match and match.group(1) in params:
            key = match.group(1)
            raise ScenarioError(
                source, ("reference", key), f"found {show(params[key])}", match.group(2)
            ) from None
        raise ScenarioError(
            source, ("reference",), f"a {spec.reference.kind} curve", text
        ) from None
    checks.check_reference(float(u_min), float(u_max), horizon, source)
    return curve, float(u_min), float(u_max)


def _model_paths(spec: ScenarioSpec, base_dir: Path, source: str) -> tuple[Path, ...]:
    """Each robot's model file (resolved and recognised as MJCF or URDF)."""
    n, given = spec.team.count, spec.team.model
    listed = isinstance(given, list)
    if listed and len(given) != n:
        raise ScenarioError(
            source, ("team", "model"), f"{len(given)} models", f"one per robot (team.count = {n})"
        )
    names = given if listed else [given]
    found: dict[str, Path] = {}
    for i, name in enumerate(names):
        if name in found:
            continue
        loc = ("team", "model", i) if listed else ("team", "model")
        try:
            path = resolve_model_path(name, base_dir)
            model_kind(path)
        except ConfigError as err:
            raise ScenarioError(
                source,
                loc,
                str(err),
                "an MJCF (.xml) or URDF (.urdf) file, relative to the scenario or models/",
            ) from None
        found[name] = path
    return tuple(found[name] for name in (given if listed else [given] * n))


def _timing(
    spec: ScenarioSpec, plant: PlantKind, horizon: float, source: str
) -> tuple[MujocoSettings | IdealSettings | PlanarSettings, float | None]:
    """The plant's settings and the control period [s] (None: continuous-time control).
    A sampled run ends exactly at the horizon: it must be a whole number (>= 1) of
    control periods."""
    settings = getattr(spec.plant, plant)
    step = (spec.plant.mujoco_planar if plant == "mujoco_planar" else spec.plant.mujoco).timestep
    if plant == "ideal" and spec.plant.ideal.mode == "continuous":
        if spec.control_dt is not None:
            raise ScenarioError(
                source,
                ("control_dt",),
                f"found {spec.control_dt:g} with the ideal plant in continuous mode",
                "null (continuous-time control), or plant.ideal.mode: sampled",
            )
        return settings, None
    dt = step if spec.control_dt is None else spec.control_dt
    if plant != "ideal":
        ratio = dt / step
        if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or round(ratio) < 1:
            raise ScenarioError(
                source,
                ("control_dt",),
                f"found {dt:g} s",
                f"a whole multiple of plant.{plant}.timestep = {step:g} s",
            )
    ticks = horizon / dt
    if round(ticks) < 1 or abs(ticks - round(ticks)) > 1e-9 * max(1.0, ticks):
        raise ScenarioError(
            source,
            ("horizon",),
            f"{horizon:g} s is {ticks:.6g} control periods of {dt:g} s",
            "a whole number (at least 1) of control periods: the run ends at the horizon",
        )
    return settings, dt


@dataclass(frozen=True)
class Scenario:
    """A validated scenario file: ``spec`` (the pydantic model), where it came from and its
    text. :meth:`resolve` turns it into arrays; loading already checked every condition."""

    spec: ScenarioSpec
    source: str
    text: str
    base_dir: Path

    def resolve(
        self, seed: int | None = None, plant: PlantKind | None = None, horizon: float | None = None
    ) -> ResolvedScenario:
        """The arrays and objects of a run, with optional overrides of the file's seed,
        plant kind and horizon [s] (re-checked: (9) and (26) depend on the horizon)."""
        return _resolve(self, seed, plant, horizon, read_models=True)

    def check(self) -> None:
        """Every condition that does not need the robot models compiled (done on load)."""
        _resolve(self, None, None, None, read_models=False)


def _override(seed: int | None, plant: str | None, horizon: float | None, source: str) -> None:
    if seed is not None and (
        isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63
    ):
        raise ScenarioError(source, ("seed",), f"override {seed!r}", "an integer in [0, 2^63)")
    if plant is not None and plant not in PLANT_KINDS:
        raise ScenarioError(
            source,
            ("plant", "kind"),
            f"override {plant!r}",
            " or ".join(f"'{k}'" for k in PLANT_KINDS),
        )
    if horizon is not None and not (
        isinstance(horizon, int | float)
        and not isinstance(horizon, bool)
        and 0.0 < horizon <= MAX_HORIZON
    ):
        raise ScenarioError(
            source, ("horizon",), f"override {horizon!r}", f"a number in (0, {MAX_HORIZON:g}] s"
        )


def _resolve(
    sc: Scenario, seed: int | None, plant: str | None, horizon: float | None, read_models: bool
) -> ResolvedScenario | None:
    spec, src = sc.spec, sc.source
    _override(seed, plant, horizon, src)
    seed = spec.seed if seed is None else int(seed)
    plant_kind: PlantKind = spec.plant.kind if plant is None else plant  # type: ignore[assignment]
    horizon = spec.horizon if horizon is None else float(horizon)
    n = spec.team.count
    names = expand.names(spec, src)
    model_paths = _model_paths(spec, sc.base_dir, src)
    R_lo = expand.per_robot(spec.team.R_lo, n, src, ("team", "R_lo"))
    R_hi = expand.per_robot(spec.team.R_hi, n, src, ("team", "R_hi"))
    checks.check_radii(R_lo, R_hi, src)
    q0 = expand.layout(spec.team.positions, n, src, ("team", "positions"))
    offsets = expand.layout(spec.formation.offsets, n, src, ("formation", "offsets"))
    g = spec.gains
    ref = _controller_ref(spec, sc.base_dir, src)
    paper = ref.kind == PAPER_KIND
    if paper and g is None:
        raise ScenarioError(
            src,
            ("gains",),
            "missing",
            "required for controller.kind do2008 (k0, k, L, Gamma; eq. 22, 25, 38, 46)",
        )
    if paper:
        _check_do2008_params(spec.controller.params, g.bump, src)
    if g is not None and n > expand.DENSE_PAIR_LIMIT and (np.ptp(R_lo) > 0 or np.ptp(R_hi) > 0):
        if g.a_ij is None or g.b_ij is None or isinstance(g.a_ij, list) or isinstance(g.b_ij, list):
            raise ScenarioError(
                src,
                ("team", "R_lo"),
                f"mixed radii in a team of {n}",
                f"uniform radii (or numbers for a_ij, b_ij) above {expand.DENSE_PAIR_LIMIT} robots",
            )
    a_default, b_default = expand.default_pairs(R_lo, R_hi)
    a_ij = expand.pair_matrix(None if g is None else g.a_ij, a_default, n, src, ("gains", "a_ij"))
    b_ij = expand.pair_matrix(None if g is None else g.b_ij, b_default, n, src, ("gains", "b_ij"))
    if paper:  # the paper's conditions (21)-(22), p: only for the paper's law
        checks.check_pair_constants(a_ij, b_ij, R_lo, R_hi, src)
        p_order = checks.check_bump(g.bump, g.p, src)
        checks.check_offsets(offsets, R_lo, b_ij, src, ("formation", "offsets"))
    checks.check_initial_gaps(q0, R_lo, a_ij, src, ("team", "positions"))
    world = resolve_world(spec.world, q0, R_lo, names, src, sc.base_dir)
    curve, u_min, u_max = _reference(spec, horizon, src)
    if paper:  # condition (26)
        checks.check_k0(g.k0, make_psi(g.psi).rho_1, u_max, g.psi, src)
    phi0 = expand.headings(spec, seed, src)
    omega0 = (
        None
        if spec.team.omega0 == "virtual"
        else expand.per_robot_rows(spec.team.omega0, n, 2, src, ("team", "omega0"))
    )
    fraction, theta_values = expand.theta_fractions(spec, src)
    if paper:
        k = expand.per_robot(g.k, n, src, ("gains", "k"))
        L = expand.spd_matrix(g.L, 2, src, ("gains", "L"))
        Gamma = expand.spd_matrix(g.Gamma, 8, src, ("gains", "Gamma"))
    settings, control_dt = _timing(spec, plant_kind, horizon, src)
    if spec.safety_filter is not None and control_dt is None:
        raise ScenarioError(
            src,
            ("safety_filter",),
            "found with continuous-time control",
            "a sampled run (control_dt set, or plant.ideal.mode: sampled): "
            "the filter solves one QP per robot per control tick",
        )
    safety_filter = _filter_level(spec.safety_filter, ref, src)
    if spec.adaptation.projection is not None:
        pr = spec.adaptation.projection
        checks.check_projection(pr.lower, pr.upper, src)
    if not read_models:
        return None
    infos = _read_models(model_paths, spec, src)
    params = tuple(infos[p].params for p in model_paths)
    theta_of = {path: info.params.Theta for path, info in infos.items()}
    theta_true = np.array([theta_of[p] for p in model_paths])
    theta_hat0 = fraction * theta_true if fraction is not None else theta_values
    torque_limit = _torque_limit(spec, plant_kind, [infos[p] for p in model_paths])
    gains = None
    try:
        if paper:
            gains = Gains(
                k0=g.k0,
                k=float(k[0]) if np.ptp(k) == 0 else k,
                L=L,
                Gamma=Gamma,
                psi=g.psi,
                bump=g.bump,
                p=p_order,
                a_ij=_compact(a_ij),
                b_ij=_compact(b_ij),
            )
        dims = RobotDims(r=np.array([p.r for p in params]), b=np.array([p.b for p in params]))
    except ConfigError as err:
        raise ScenarioError(src, ("gains",), "gains the controller refuses", str(err)) from None
    robots = tuple(
        RobotInfo(
            index=i,
            name=names[i],
            offset=offsets[i].copy(),
            r=float(params[i].r),
            b=float(params[i].b),
            R_lo=float(R_lo[i]),
            R_hi=float(R_hi[i]),
            torque_limit=torque_limit,
            control_dt=control_dt,
        )
        for i in range(n)
    )
    if paper:
        controller_params = {
            "gains": gains,
            "theta_hat0": theta_hat0,
            "adaptation": adaptation_options(spec.adaptation),
            **spec.controller.params,
        }
    else:
        controller_params = dict(spec.controller.params)
    setup = ControllerSetup(ref, controller_params, robots, names)
    _check_builds(setup, src)
    return ResolvedScenario(
        name=spec.name,
        source=src,
        text=sc.text,
        n=n,
        names=names,
        model_paths=model_paths,
        params=params,
        pose0=np.column_stack([q0, phi0]),
        omega0=omega0,
        offsets=offsets,
        R_lo=R_lo,
        R_hi=R_hi,
        a_ij=a_ij,
        b_ij=b_ij,
        theta_true=theta_true,
        theta_hat0=theta_hat0,
        headings_mode=spec.team.headings.mode,
        reference=curve,
        u_od_bounds=(u_min, u_max),
        gains=gains,
        dims=dims,
        plant=plant_kind,
        plant_settings=settings,
        control_dt=control_dt,
        torque_limit=torque_limit,
        horizon=horizon,
        seed=seed,
        adaptation=spec.adaptation,
        sensing=spec.sensing,
        faults=spec.faults,
        record=spec.record,
        controller=setup,
        world=world,
        safety_filter=safety_filter,
        hull=infos[model_paths[0]].hull,
    )


def adaptation_options(a: Adaptation) -> AdaptationOptions:
    """The scenario's adaptation settings as the do2008 controller's
    :class:`~formation_ctrl.deviations.AdaptationOptions`."""
    pr = a.projection
    return AdaptationOptions(
        enabled=a.enabled,
        freeze_while_saturated=a.freeze_while_saturated,
        lower=None if pr is None else np.array(pr.lower, dtype=float),
        upper=None if pr is None else np.array(pr.upper, dtype=float),
    )


def _filter_level(spec: SafetyFilter | None, ref: ControllerRef, src: str) -> SafetyFilter | None:
    """The section with its ``level`` resolved: ``auto`` is ``velocity`` for a controller
    with the velocity face (:class:`~formation_ctrl.controllers.base.VelocityCommand`),
    else ``torque``; ``velocity`` without that face is a one-line ScenarioError."""
    if spec is None:
        return None
    has_face = issubclass(ref.load(), VelocityCommand)
    if spec.level == "velocity" and not has_face:
        raise ScenarioError(
            src,
            ("safety_filter", "level"),
            f"found 'velocity' with controller {ref.label}, which has no "
            "velocity command (no VelocityCommand face)",
            "torque or auto for it; velocity for a controller with that face, "
            "e.g. kind: consensus (docs/safety.md)",
        )
    if spec.level != "auto":
        return spec
    return spec.model_copy(update={"level": "velocity" if has_face else "torque"})


def _controller_ref(spec: ScenarioSpec, base_dir: Path, src: str) -> ControllerRef:
    """The controller's class reference, its class loaded once to check it (one-line
    ScenarioError naming ``controller.entry`` or ``controller.kind``)."""
    c = spec.controller
    ref = ControllerRef(c.kind, c.entry, Path(base_dir))
    try:
        ref.load()
    except ConfigError as err:
        loc = ("controller", "entry") if (c.kind == PYTHON or c.entry) else ("controller", "kind")
        raise ScenarioError(
            src,
            loc,
            str(err),
            "a Controller subclass: kind python with entry "
            "'file.py:Class' (relative to the scenario) or 'module:Class', or "
            "a kind `formation-ctrl controllers` lists",
        ) from None
    return ref


def _check_do2008_params(params: dict, bump: str, src: str) -> None:
    """The scenario's ``controller.params`` for do2008: ``backend`` only."""
    for key, value in params.items():
        if key not in _DO2008_PARAMS:
            raise ScenarioError(
                src,
                ("controller", "params", key),
                "unknown for do2008",
                "backend (its gains are the gains section)",
            )
        if value not in _DO2008_PARAMS[key]:
            raise ScenarioError(
                src,
                ("controller", "params", key),
                f"found {value!r}",
                " or ".join(_DO2008_PARAMS[key]),
            )
    if params.get("backend") == "compiled" and bump == "smooth":
        raise ScenarioError(
            src,
            ("controller", "params", "backend"),
            "found compiled with gains.bump 'smooth'",
            "numpy, or no backend: the compiled backend implements the polynomial bump only",
        )


def _check_builds(setup: ControllerSetup, src: str) -> None:
    """Build robot 0's controller once: params it rejects are a one-line ScenarioError
    naming ``controller.params`` (nothing is written)."""
    cls = setup.ref.load()
    try:
        cls(setup.robots[0], setup.params)
    except Exception as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ScenarioError(
            src,
            ("controller", "params"),
            f"{cls.__name__} refused them: {first}",
            "params the controller accepts",
        ) from None


def _compact(pairs: np.ndarray) -> float | np.ndarray:
    """A shared pair value as a scalar (the controller broadcasts it), else the matrix."""
    return float(pairs[0, 0]) if pairs.strides == (0, 0) else pairs


def _read_models(paths: tuple[Path, ...], spec: ScenarioSpec, source: str) -> dict[Path, ModelInfo]:
    infos: dict[Path, ModelInfo] = {}
    for i, path in enumerate(paths):
        if path not in infos:
            loc = ("team", "model", i) if isinstance(spec.team.model, list) else ("team", "model")
            try:
                infos[path] = read_model(path)
            except ConfigError as err:
                raise ScenarioError(
                    source, loc, str(err), "a robot model MuJoCo compiles, with two wheel hinges"
                ) from None
    return infos


def _torque_limit(spec: ScenarioSpec, plant: PlantKind, infos: list[ModelInfo]) -> float | None:
    """``model``: the actuators' limit on MuJoCo, none on the ideal plant (eq. 5 has no
    actuator); a number applies to both plants; null means unlimited."""
    if spec.torque_limit != "model":
        return spec.torque_limit  # type: ignore[return-value]
    if plant == "ideal":
        return None
    limits = [info.torque_limit for info in infos if info.torque_limit is not None]
    return min(limits) if limits else None
