"""The planar velocity-level model of a differential-drive robot, built from its contact model.

A robot of ``models/`` (MJCF or URDF) is a chassis with a free joint and two wheels rolling
on a floor through contacts. The planar model keeps only what eq. (1)-(5) of [Do2008] holds,
read from that robot by the one parameter reader
(:func:`formation_ctrl.models.mjcf_xml.params_from_model`), so there is one source of the
robot's numbers:

- body ``chassis`` with joints ``root_x``, ``root_y`` (slides along the world x, y axes)
  and ``root_yaw`` (hinge about z), all at P0: ``qpos`` is the pose (x, y, phi) of P0 and
  the hinge angle is continuous (never wrapped). The body carries the whole robot: mass
  m = m_c + 2 m_w (eq. 3), centre of mass x_G = m_c a / m ahead of P0, yaw inertia
  I - m x_G^2 about it, so that about P0 it is I = m_c a^2 + 2 m_w b^2 + I_c + 2 I_m
  (eq. 3). Roll and pitch have no degree of freedom; their inertia (set equal to the yaw
  value) does not enter the motion.
- fixed tendons ``right_wheel`` and ``left_wheel``: the wheel speeds of eq. (4),
  omega_1,2 = (cos phi xdot + sin phi ydot +/- b phidot) / r — a function of the velocity
  of P0, which is why the joints sit at P0. Each has ``damping`` d_kk (the wheel's viscous
  friction, a torque -d omega_k on the wheel) and ``armature`` I_w (the wheel's spin
  inertia, kinetic energy I_w omega_k^2 / 2), and carries the wheel motor (``motor`` on the
  tendon, the source's gear and ctrlrange).
- fixed tendon ``lateral``: the lateral velocity of P0, -sin phi xdot + cos phi ydot, with
  damping ``lateral_damping`` (1e6 N s/m by default): the no-slip constraint of the wheels
  as a stiff velocity-level penalty.
- the hull geoms of the source (its ``contype 2 conaffinity 2`` geoms, robot–robot
  contacts) at their place in the chassis frame; no floor and no gravity (nothing
  vertical moves).

The tendon coefficients that hold cos phi and sin phi (``wrap_prm``) are the plant's to
rewrite before every physics step (:mod:`formation_ctrl.plants.planar`); the model is
built at phi = 0. Why this reproduces eq. (5): with the lateral velocity held at zero, the
motion is qdot = S(phi) [v, w] with S = [[cos phi, 0], [sin phi, 0], [0, 1]]; the tendon
Jacobians then are the constant rows B of eq. (4), the rigid body's kinetic energy with
the offset centre of mass gives M(q) and C(qdot) of eq. (1)-(3) restricted to S, and
the tendon armature adds I_w to m11 (eq. 3); the terms of the armature that depend on
phi are proportional to the lateral velocity and vanish with it.

Derivation, step by step (checked in tests/plants/test_planar.py):

1. Generalised coordinates q = (x, y, phi) of P0; the no-slip constraint of the wheels is
   -sin phi xdot + cos phi ydot = 0 (P0 moves along the heading), so qdot = G omega with
   G = S(phi) B^-1, B the wheel map of eq. (4).
2. Kinetic energy T = m |v_P0|^2 / 2 + m_c a (rotated x-axis . v_P0) phidot + I phidot^2 / 2
   + I_w (omega_1^2 + omega_2^2) / 2: the first three terms are one rigid body of mass m
   with its centre of mass x_G = m_c a / m ahead of P0 and yaw inertia I about P0
   (:func:`chassis_inertial`), the last the two tendons' armature I_w.
3. Generalised forces: tau_k and -d_kk omega_k act along wheel tendon k (virtual work
   tau_k omega_k), i.e. J_k^T (tau_k - d_kk omega_k) with J_k = dq omega_k.
4. Restricting Lagrange's equations to qdot = G omega gives G^T M G = [[m11, m12], [m12,
   m11]] and G^T (M Gdot omega + bias) = C(phidot) omega with c = r^2 m_c a / (2 b): eq.
   (1)-(3) and, through eq. (4), eq. (5)-(6). The test computes both from the compiled model.
5. The constraint is a damper: a lateral force -c_lat (lateral velocity of P0), c_lat =
   1e6 N s/m, integrated implicitly (``implicitfast``); its time constant m / c_lat =
   32 us is far below the step, so the constraint holds to the step's accuracy. Because
   the Jacobians are written at the heading of the start of each step, the lateral
   velocity left after a step is about v w h (0.54 mm/s at v = 0.09 m/s, w = 3 rad/s,
   h = 2 ms); raising c_lat above 1e5 changes nothing measurable.

Measured agreement with eq. (5) (``python -m benchmarks.agreement``, open loop,
torques held 10 ms, 2 ms step; the contact model of ``models/diffdrive`` in brackets):

| profile | v %pk | w %pk | pos [mm] | phi | lat [mm/s] |
|---|---|---|---|---|---|
| constant [12, 6] N m | 0.98 (0.99) | 0.42 (0.43) | 0.06 (0.21) | 3.3e-5 (5.4e-5) | 0.02 (0.05) |
| sines 30 / 25 N m | 0.16 (0.16) | 0.16 (0.17) | 0.16 (0.46) | 1.1e-4 (3.1e-4) | 0.19 (0.39) |
| [7, 4] -> [-7, -4] N m | 1.96 (1.96) | 0.85 (0.88) | 0.06 (0.08) | 3.3e-5 (4.7e-5) | 0.01 (0.03) |
| step [60, 20] N m | 0.98 (57) | 0.41 (129) | 0.61 (35) | 2.2e-4 (3.7e-2) | 0.72 (1.4) |

The v, w errors are those of backward Euler on the wheel damping (time constants
Mbar11/d = 36.5 ms, Mbar22/d = 85 ms), exactly as on the contact model; every error
halves with the step (1 ms: 0.03 / 0.08 / 0.03 / 0.32 mm). The model has no wheel slip:
beyond traction it still follows eq. (5), where the contact robot's wheels spin. In closed
loop (scenarios/smoke.yaml, 1 s, 2 ms control period) it stays within 0.38 mm / 0.36 mrad
of eq. (5) sampled alike; the contact model ends 18 mm / 26 mrad away, having slipped
under the law's first 119 N m.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from formation_ctrl.errors import ModelError
from formation_ctrl.models.mjcf_xml import params_from_model
from formation_ctrl.params import DiffDriveParams

TIMESTEP = 0.002
"""[s] the default physics step."""

LATERAL_DAMPING = 1e6
"""[N s/m] the default damping of the lateral velocity of P0 (the no-slip penalty)."""

INTEGRATORS = {
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "discrete": mujoco.mjtIntegrator.mjINT_DISCRETE,
}
"""Integrators that treat tendon damping implicitly; Euler and RK4 diverge on the stiff
lateral damping (a time constant m / 1e6 = 32 us against a 2 ms step)."""

JOINTS = ("root_x", "root_y", "root_yaw")
WHEEL_TENDONS = ("right_wheel", "left_wheel")
LATERAL = "lateral"
PRIMITIVES = frozenset(
    int(t)
    for t in (
        mujoco.mjtGeom.mjGEOM_SPHERE,
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        mujoco.mjtGeom.mjGEOM_ELLIPSOID,
        mujoco.mjtGeom.mjGEOM_CYLINDER,
        mujoco.mjtGeom.mjGEOM_BOX,
    )
)
"""Hull shapes the planar model can copy (no mesh assets are carried over)."""
HULL_BITS = 2
"""The contact bit of hull geoms (platform-notes.md): hulls meet only hulls."""


def _hull_geoms(robot: mujoco.MjModel) -> list[dict]:
    """Every geom with contype = conaffinity = HULL_BITS, in the chassis frame (the root
    body's frame, at P0 on the floor), at the model's reference configuration."""
    d = mujoco.MjData(robot)
    mujoco.mj_kinematics(robot, d)
    roots = np.flatnonzero((robot.body_parentid == 0) & (np.arange(robot.nbody) > 0))
    if roots.size != 1:
        raise ModelError(f"the planar model needs a robot with one root body, got {roots.size}")
    R, p = d.xmat[roots[0]].reshape(3, 3), d.xpos[roots[0]]
    hulls = []
    hull = (robot.geom_contype == HULL_BITS) & (robot.geom_conaffinity == HULL_BITS)
    for g in np.flatnonzero(hull):
        if int(robot.geom_type[g]) not in PRIMITIVES:
            name = mujoco.mj_id2name(robot, mujoco.mjtObj.mjOBJ_GEOM, g)
            raise ModelError(
                f"hull geom {name or g} is a {mujoco.mjtGeom(robot.geom_type[g]).name}"
                ": the planar model copies primitive hulls only"
            )
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, (R.T @ d.geom_xmat[g].reshape(3, 3)).ravel())
        hulls.append(
            {
                "name": mujoco.mj_id2name(robot, mujoco.mjtObj.mjOBJ_GEOM, g) or f"hull_{g}",
                "type": robot.geom_type[g],
                "size": robot.geom_size[g].copy(),
                "pos": R.T @ (d.geom_xpos[g] - p),
                "quat": quat,
                "condim": int(robot.geom_condim[g]),
                "friction": robot.geom_friction[g].copy(),
                "solref": robot.geom_solref[g].copy(),
                "solimp": robot.geom_solimp[g].copy(),
            }
        )
    if not hulls:
        raise ModelError("the robot has no hull geom (contype 2, conaffinity 2) to collide with")
    return hulls


def _wheel_motors(robot: mujoco.MjModel) -> list[tuple[float, np.ndarray | None]]:
    """(gear, ctrlrange or None) of the actuators named ``right_wheel``, ``left_wheel``."""
    out = []
    for name in WHEEL_TENDONS:
        a = mujoco.mj_name2id(robot, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        if a < 0:
            raise ModelError(f"the robot has no actuator {name!r}")
        limited = bool(robot.actuator_ctrllimited[a])
        out.append(
            (
                float(robot.actuator_gear[a, 0]),
                robot.actuator_ctrlrange[a].copy() if limited else None,
            )
        )
    return out


def chassis_inertial(p: DiffDriveParams) -> tuple[float, float, float]:
    """Mass m (eq. 3) [kg], centre of mass x_G = m_c a / m ahead of P0 [m] and yaw inertia
    I - m x_G^2 about it [kg m^2] of the whole robot as one rigid body (I of eq. 3)."""
    x_G = p.m_c * p.a / p.m
    return p.m, x_G, p.I - p.m * x_G**2


def planar_spec(
    robot: mujoco.MjModel,
    name: str = "diffdrive",
    lateral_damping: float = LATERAL_DAMPING,
    timestep: float = TIMESTEP,
    integrator: str = "implicitfast",
) -> mujoco.MjSpec:
    """The planar model (module docstring), named ``<name> planar``, of the compiled
    one-robot contact model ``robot``."""
    if not (math.isfinite(lateral_damping) and lateral_damping > 0.0):
        raise ModelError(f"lateral_damping must be positive and finite, got {lateral_damping}")
    if integrator not in INTEGRATORS:
        raise ModelError(
            f"integrator {integrator!r}: the planar model needs one of "
            f"{sorted(INTEGRATORS)} (Euler and RK4 diverge on its stiff damping)"
        )
    p = params_from_model(robot)
    spec = mujoco.MjSpec()
    spec.modelname = f"{name} planar"
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    spec.option.timestep = timestep
    spec.option.integrator = INTEGRATORS[integrator]
    spec.option.gravity = [0.0, 0.0, 0.0]
    chassis = spec.worldbody.add_body(name="chassis")
    for name, kind, axis in zip(
        JOINTS,
        (mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE),
        ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
        strict=True,
    ):
        chassis.add_joint(name=name, type=kind, axis=axis)
    mass, x_G, I_G = chassis_inertial(p)
    chassis.explicitinertial = True
    chassis.mass = mass
    chassis.ipos = [x_G, 0.0, 0.0]
    chassis.iquat = [1.0, 0.0, 0.0, 0.0]
    chassis.inertia = [I_G, I_G, I_G]
    for hull in _hull_geoms(robot):
        chassis.add_geom(
            name=hull["name"],
            type=hull["type"],
            size=hull["size"],
            pos=hull["pos"],
            quat=hull["quat"],
            contype=HULL_BITS,
            conaffinity=HULL_BITS,
            condim=hull["condim"],
            friction=hull["friction"],
            solref=hull["solref"],
            solimp=hull["solimp"],
            density=0.0,
            group=3,
        )
    for (name, sign, d_kk), (gear, ctrlrange) in zip(
        ((WHEEL_TENDONS[0], 1.0, p.d11), (WHEEL_TENDONS[1], -1.0, p.d22)),
        _wheel_motors(robot),
        strict=True,
    ):
        tendon = spec.add_tendon(name=name)
        tendon.damping = [d_kk, 0.0, 0.0]
        tendon.armature = p.I_w
        tendon.wrap_joint(JOINTS[0], 1.0 / p.r)  # cos(0) / r
        tendon.wrap_joint(JOINTS[1], 0.0)  # sin(0) / r
        tendon.wrap_joint(JOINTS[2], sign * p.b / p.r)
        motor = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_TENDON)
        motor.set_to_motor()
        motor.gear[0] = gear
        if ctrlrange is not None:
            motor.ctrlrange = ctrlrange
    lateral = spec.add_tendon(name=LATERAL)
    lateral.damping = [lateral_damping, 0.0, 0.0]
    lateral.wrap_joint(JOINTS[0], 0.0)  # -sin(0)
    lateral.wrap_joint(JOINTS[1], 1.0)  # cos(0)
    return spec
