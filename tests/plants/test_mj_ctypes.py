"""libmujoco's mj_step called from compiled code (formation_ctrl.plants.mj_ctypes) steps
the same data as the binding's mujoco.mj_step, to the bit."""

from __future__ import annotations

import numba
import numpy as np

from formation_ctrl.plants.mj_ctypes import MJ_STEP, addresses
from formation_ctrl.plants.planar import PlanarPlant


@numba.njit
def _steps(step, m_addr, d_addr, ctrl, tau, nstep):
    for k in range(tau.shape[0]):
        ctrl[:] = tau[k]
        for _ in range(nstep):
            step(m_addr, d_addr)


def test_compiled_mj_step_is_the_bindings_step() -> None:
    import mujoco

    pose0 = np.array([[0.0, 0.0, 0.0], [0.7, 0.1, 3.0], [-0.6, 0.2, 1.0]])  # two touch
    plant = PlanarPlant(pose0, omega0=np.full((3, 2), 5.0))
    m = plant.model
    tau = np.random.default_rng(0).uniform(-50.0, 50.0, (40, m.nu))
    a, b = plant.initial_data(), plant.initial_data()
    for row in tau:
        a.ctrl[:] = row
        mujoco.mj_step(m, a, 3)
    _steps(MJ_STEP, *addresses(m, b), b.ctrl, tau, 3)
    assert a.time == b.time and a.ncon == b.ncon
    for name in ("qpos", "qvel", "qacc", "act"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert np.any(a.qpos != plant.initial_data().qpos)
