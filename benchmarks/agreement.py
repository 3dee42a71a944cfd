"""How closely the MuJoCo robots follow eq. (5) of [Do2008]: open-loop torque profiles.

Two MuJoCo plants are measured: ``mujoco`` (:class:`MujocoPlant`, the contact model) and
``mujoco_planar`` (:class:`PlanarPlant`, the planar velocity-level model). Each gets the
same wheel torques as the ideal plant, sampled every ``control_dt`` and held (zero-order
hold), so any difference is the physics: contact compliance, the integrator, wheel slip.
``python -m benchmarks.agreement`` (from the repository's root) prints, per plant and
profile, the largest errors of v, w (and the peaks they are relative to), of the position
and heading of P0, the traction the profile asks for relative to what friction can give (a
property of the profile and the contact robot, the same for both plants), the slip, and
the cost of one physics step for teams of 1, 10 and 100 robots (``--sizes``). The model
README and :mod:`formation_ctrl.models.planar_model` quote these tables;
tests/plants/test_agreement.py and tests/plants/test_planar.py assert on them.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from formation_ctrl.params import DiffDriveParams
from formation_ctrl.plants.ideal import IdealPlant
from formation_ctrl.plants.mujoco import DEFAULT_MODEL, build_world, robot_prefix
from formation_ctrl.plants.planar import PlanarPlant
from formation_ctrl.plants.registry import plant_class

GRAVITY = 9.81
PLANTS = ("mujoco", "mujoco_planar")
"""The MuJoCo plants compared with eq. (5), by their kind in the plant registry."""


@dataclass(frozen=True)
class TorqueProfile:
    """Wheel torques ``tau(t)`` (T,) -> (T, 2) [N m] over ``duration`` [s] from rest."""

    name: str
    duration: float
    tau: Callable[[np.ndarray], np.ndarray]
    within_traction: bool


def _constant(t: np.ndarray) -> np.ndarray:
    return np.broadcast_to([12.0, 6.0], (t.size, 2))


def _sines(t: np.ndarray) -> np.ndarray:
    return np.stack(
        [30.0 * np.sin(2 * np.pi * 0.2 * t), 25.0 * np.sin(2 * np.pi * 0.35 * t)], axis=1
    )


def _reversal(t: np.ndarray) -> np.ndarray:
    sign = np.where(t < 2.5, 1.0, -1.0)[:, None]
    return sign * np.array([7.0, 4.0])


def _slip(t: np.ndarray) -> np.ndarray:
    return np.broadcast_to([60.0, 20.0], (t.size, 2))


PROFILES = (
    TorqueProfile("constant [12, 6] N m, 5 s", 5.0, _constant, True),
    TorqueProfile("sines 30 N m 0.2 Hz / 25 N m 0.35 Hz, 10 s", 10.0, _sines, True),
    TorqueProfile("step [7, 4] -> [-7, -4] N m at 2.5 s, 5 s", 5.0, _reversal, True),
    TorqueProfile("step [60, 20] N m, 2 s (beyond traction)", 2.0, _slip, False),
)


@dataclass(frozen=True)
class Agreement:
    """Largest differences MuJoCo - ideal over a profile, and the slip of the MuJoCo robot.

    Errors: v [m/s], w [rad/s] (from the wheel speeds, eq. 4), position of P0 [m],
    heading [rad]; ``peak_v``, ``peak_w``: max |v|, |w| of the ideal run.
    ``traction_ratio``: the largest wheel force the ideal motion needs over mu N (static
    normal load); < 1 means rolling without slip is physically possible.
    ``max_lateral_slip``: max |lateral velocity of P0| [m/s];
    ``max_longitudinal_slip``: max |v from wheel speeds - forward velocity of P0| [m/s].
    """

    profile: str
    max_err_v: float
    max_err_w: float
    peak_v: float
    peak_w: float
    max_err_pos: float
    max_err_phi: float
    traction_ratio: float
    max_lateral_slip: float
    max_longitudinal_slip: float

    @property
    def rel_err_v(self) -> float:
        return self.max_err_v / self.peak_v

    @property
    def rel_err_w(self) -> float:
        return self.max_err_w / self.peak_w


def wheel_normal_load(model: mujoco.MjModel, prefix: str = "robot_00/") -> float:
    """Static normal load on one wheel [N]: the weight less what the caster carries."""
    chassis = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, prefix + "chassis")
    caster = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, prefix + "caster")
    m_c, a = model.body_mass[chassis], model.body_ipos[chassis, 0]
    x_caster = model.geom_pos[caster, 0]
    m_w = model.body_mass[
        mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, prefix + "right_wheel")
    ]
    return 0.5 * GRAVITY * (m_c * (1.0 - a / x_caster) + 2.0 * m_w)


def traction_ratio(
    p: DiffDriveParams, t: np.ndarray, tau: np.ndarray, vel: np.ndarray, mu: float, load: float
) -> float:
    """Largest ``|F_wheel| / (mu N)`` along an ideal (no-slip) motion.

    Longitudinal force of wheel k: ``(tau_k - d omega_k - I_w omega_k_dot) / r``; the lateral
    force ``m v w + m_c a w_dot`` (Newton's law for the whole robot; the caster is
    frictionless) is shared equally by the two wheels.
    """
    omega = np.stack([(vel[:, 0] + p.b * vel[:, 1]) / p.r, (vel[:, 0] - p.b * vel[:, 1]) / p.r], 1)
    omega_dot = np.gradient(omega, t, axis=0)
    w_dot = np.gradient(vel[:, 1], t)
    damping = np.array([p.d11, p.d22])
    F_long = (tau - damping * omega - p.I_w * omega_dot) / p.r
    F_lat = 0.5 * (p.m * vel[:, 0] * vel[:, 1] + p.m_c * p.a * w_dot)
    return float(np.max(np.hypot(F_long, F_lat[:, None])) / (mu * load))


def compare(
    profile: TorqueProfile, control_dt: float = 0.01, plant: str = "mujoco", **plant_options
) -> Agreement:
    """Drive the MuJoCo ``plant`` (one of :data:`PLANTS`, built with ``plant_options``)
    and the ideal plant with ``profile`` (torques held over ``control_dt``) and compare."""
    pose0 = np.array([[0.0, 0.0, 0.3]])
    mj = plant_class(plant)(pose0, **plant_options)
    ideal = IdealPlant(mj.params, pose0, substep=0.005)
    steps = round(profile.duration / control_dt)
    t = control_dt * np.arange(steps)
    taus = np.ascontiguousarray(profile.tau(t))
    rows = np.zeros((steps + 1, 2, 5))
    body = np.zeros((steps + 1, 3))
    for k in range(steps + 1):
        a, b = mj.read(), ideal.read()
        rows[k, 0] = np.r_[a.pose[0], a.vel[0]]
        rows[k, 1] = np.r_[b.pose[0], b.vel[0]]
        body[k] = a.body_vel[0]
        if k < steps:
            mj.apply(taus[k : k + 1])
            ideal.apply(taus[k : k + 1])
            mj.advance(control_dt)
            ideal.advance(control_dt)
    err = rows[:, 0] - rows[:, 1]
    contact = mj.model if plant == "mujoco" else _contact_robot(plant_options)
    geom = mujoco.mj_name2id(contact, mujoco.mjtObj.mjOBJ_GEOM, robot_prefix(0, 1) + "right_wheel")
    tt = control_dt * np.arange(steps + 1)
    tau_full = np.vstack([taus, taus[-1:]])
    return Agreement(
        profile=profile.name,
        max_err_v=float(np.max(np.abs(err[:, 3]))),
        max_err_w=float(np.max(np.abs(err[:, 4]))),
        peak_v=float(np.max(np.abs(rows[:, 1, 3]))),
        peak_w=float(np.max(np.abs(rows[:, 1, 4]))),
        max_err_pos=float(np.max(np.hypot(err[:, 0], err[:, 1]))),
        max_err_phi=float(np.max(np.abs(err[:, 2]))),
        traction_ratio=traction_ratio(
            mj.params,
            tt,
            tau_full,
            rows[:, 1, 3:5],
            float(contact.geom_friction[geom, 0]),
            wheel_normal_load(contact),
        ),
        max_lateral_slip=float(np.max(np.abs(body[:, 1]))),
        max_longitudinal_slip=float(np.max(np.abs(rows[:, 0, 3] - body[:, 0]))),
    )


def _contact_robot(plant_options: dict) -> mujoco.MjModel:
    """The contact model of the robot a planar plant was built from (for the traction)."""
    return build_world(1, plant_options.get("model_path", DEFAULT_MODEL)).compile()


def step_cost(
    n: int,
    steps: int = 500,
    spacing: float = 4.0,
    seed: int = 0,
    plant: str = "mujoco",
    **plant_options,
) -> float:
    """CPU seconds per physics step for ``n`` robots on a grid under random in-traction
    torques: a bare ``mj_step`` on the contact model; on the planar model the rewrite of
    the heading coefficients and one ``mj_step`` (what :meth:`PlanarPlant.advance` does).

    Process time, not wall time, so that other jobs on the machine inflate it less.
    """
    side = int(np.ceil(np.sqrt(n)))
    idx = np.arange(n)
    pose0 = np.stack([spacing * (idx % side), spacing * (idx // side), np.zeros(n)], 1)
    built = plant_class(plant)(pose0, **plant_options)
    tau = np.random.default_rng(seed).uniform(-8.0, 8.0, size=(n, 2))
    if isinstance(built, PlanarPlant):
        built.apply(tau)
        built.advance(50 * built.timestep)
        start = time.process_time()
        built.advance(steps * built.timestep)
        return (time.process_time() - start) / steps
    d = built.initial_data()
    d.ctrl[built.index.ctrl] = tau
    mujoco.mj_step(built.model, d, 50)
    start = time.process_time()
    mujoco.mj_step(built.model, d, steps)
    return (time.process_time() - start) / steps


def build_time(n: int) -> tuple[float, float]:
    """Seconds to build the spec of an ``n``-robot world and to compile it."""
    start = time.perf_counter()
    spec = build_world(n)
    built = time.perf_counter()
    spec.compile()
    return built - start, time.perf_counter() - built


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timestep", type=float, default=None, help="override [s]")
    parser.add_argument("--integrator", default=None, help="override, e.g. implicitfast")
    parser.add_argument(
        "--plant",
        choices=sorted(PLANTS),
        action="append",
        help="the plant(s) to measure (default: both)",
    )
    parser.add_argument(
        "--sizes", type=int, nargs="+", default=[1, 10, 100], help="team sizes for the step cost"
    )
    parser.add_argument("--build", action="store_true", help="also time world builds")
    args = parser.parse_args(argv)
    opts = {"timestep": args.timestep, "integrator": args.integrator}
    head = (
        f"{'profile':46s} {'err v':>8s} {'%pk':>5s} {'err w':>8s} {'%pk':>5s} {'pos':>8s} "
        f"{'phi':>8s} {'F/muN':>6s} {'lat':>8s} {'long':>8s}"
    )
    plants = args.plant or list(PLANTS)
    for plant in plants:
        print(f"plant {plant}")
        print(head)
        for prof in PROFILES:
            r = compare(prof, plant=plant, **opts)
            print(
                f"{r.profile:46s} {r.max_err_v:8.2e} {100 * r.rel_err_v:5.2f} "
                f"{r.max_err_w:8.2e} {100 * r.rel_err_w:5.2f} {r.max_err_pos:8.2e} "
                f"{r.max_err_phi:8.2e} {r.traction_ratio:6.2f} {r.max_lateral_slip:8.2e} "
                f"{r.max_longitudinal_slip:8.2e}"
            )
    print("units: m/s, rad/s, m, rad; %pk: error in % of the ideal run's peak |v|, |w|;")
    print("lat/long: max lateral velocity of P0 / max (wheel-odometry v - forward velocity)")
    for n in args.sizes:
        for plant in plants:
            cost = step_cost(n, plant=plant, **opts)
            print(f"{plant:13s} N = {n:4d}: {1e6 * cost:8.1f} us CPU per step")
    for n in (10, 100, 1000) if args.build else ():
        spec_s, compile_s = build_time(n)
        print(f"world of N = {n:4d}: spec {spec_s:6.3f} s, compile {compile_s:6.3f} s")


if __name__ == "__main__":
    main()
