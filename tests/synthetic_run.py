"""The synthetic run shared by the recording tests (recording/test_round_trip.py,
recording/test_metrics.py, test_security.py): its numbers are known in closed form.


The synthetic run: 4 robots in a column along y (offsets l_i = (0, 4 i), R_lo = 1.8 m, so
neighbours' safety gap is 0.4 m in formation) follow q_od = (u t, 0), phi_od = 0, with
position errors e_i(t) = (a_i, b_i) f(t), f(t) = t exp(-t / tau). Robots 1 and 2 share a_i,
so their distance is 4 + (b_2 - b_1) f(t), smallest at t = tau. Control ticks at 1 kHz,
recorded at 100 Hz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from formation_ctrl.recording import Recorder, TickSeries

N = 4
NAMES = [f"robot_{i:02d}" for i in range(N)]
R_LO = np.full(N, 1.8)
R_HI = np.full(N, 5.0)
OFFSETS = np.array([[0.0, 4.0 * i] for i in range(N)])
U = 1.0
TAU = 2.0
A = np.array([0.5, 0.3, 0.3, -0.4])
H = np.array([1.0, 0.5, -0.8, 3.0])
W = np.array([0.0, 2.0 * np.pi - 0.05, 0.0, 0.0])  # robot 1 turned a full circle
TAU_LIMIT = 300.0
SPIKE_T, SPIKE_NM = 0.005, 1.0e8  # a torque request between two recorded samples
CONTROL_HZ = 1000
RATE_HZ = 100.0
SCENARIO_TEXT = "name: synthetic\nrobots: 4\n"


def f(t):
    return t * np.exp(-t / TAU)


def f_dot(t):
    return (1.0 - t / TAU) * np.exp(-t / TAU)


def gap_12(t, b):
    """Safety gap of robots 1 and 2 [m]."""
    return 4.0 + (b[2] - b[1]) * f(t) - 3.6


def lyapunov(t):
    return 10.0 * np.exp(-t) + 0.5 * (t >= 5.0)


def synthetic_ticks(t: np.ndarray, b: np.ndarray) -> list[TickSeries]:
    """The team at times ``t``, every field consistent with the positions (vectorised)."""
    K = t.size
    tc = t[:, None]
    q_od = np.column_stack([U * t, np.zeros(K)])
    err = np.stack([A, b], axis=1)[None] * f(t)[:, None, None]
    q_d = q_od[:, None, :] + OFFSETS[None]
    q = q_d + err
    heading_error = H[None] * np.exp(-tc / TAU) + W[None]
    diff = q[:, :, None, :] - q[:, None, :, :]
    distances = np.sqrt(np.sum(diff**2, axis=3))
    iu, ju = np.triu_indices(N, 1)
    pair_gaps = distances[:, iu, ju] - (R_LO[iu] + R_LO[ju])[None]
    with np.errstate(invalid="ignore"):
        log10_gap_all = np.where(
            np.all(pair_gaps > 0, axis=1), np.sum(np.log10(np.abs(pair_gaps)), axis=1), np.nan
        )
    qdot = np.stack([U + A[None] * f_dot(tc), b[None] * f_dot(tc)], axis=2)
    vel = np.stack([np.linalg.norm(qdot, axis=2), -H[None] / TAU * np.exp(-tc / TAU)], axis=2)
    decay = (np.arange(N) + 1.0)[None] * np.exp(-tc / 0.1)
    req = np.stack([50.0 + 1000.0 * decay, 50.0 - 500.0 * decay], axis=2)
    req[t == SPIKE_T, 2, 0] = SPIKE_NM
    theta_true = np.tile(np.arange(8.0), (N, 1))
    slip = 0.01 * (np.arange(N) + 1.0)[None] * np.abs(np.sin(tc))
    return [
        TickSeries(
            pose=np.column_stack([q[k], heading_error[k]]),
            vel=vel[k],
            tau=np.clip(req[k], -TAU_LIMIT, TAU_LIMIT),
            tau_requested=req[k],
            ref_q_od=q_od[k],
            ref_phi_od=0.0,
            q_d=q_d[k],
            position_error=err[k],
            heading_error=heading_error[k],
            theta_true=theta_true,
            distances=distances[k],
            min_gap=float(pair_gaps[k].min()),
            log10_gap_all=float(log10_gap_all[k]),
            negative_gaps=int(np.count_nonzero(pair_gaps[k] < 0.0)),
            lyapunov=float(lyapunov(t[k])),
            saturated=np.any(np.abs(req[k]) > TAU_LIMIT, axis=1),
            slip=slip[k],
            safety_violations=int(np.count_nonzero(pair_gaps[k] < 0.0)),
            contacts=int(np.count_nonzero(pair_gaps[k] < -0.02)),
            controller={
                "theta_hat": theta_true * (1.0 + math.exp(-t[k])),
                "alpha": np.column_stack([np.zeros(N), np.full(N, U), np.zeros(N)]),
            },
            controller_columns={"alpha": ("alpha_phi", "alpha_v", "alpha_w")},
        )
        for k in range(K)
    ]


def tick(t: float, b: np.ndarray) -> TickSeries:
    """The team at time ``t``."""
    return synthetic_ticks(np.array([t]), b)[0]


@dataclass(frozen=True)
class Run:
    path: Path
    b: np.ndarray
    t_end: float
    ticks: int


def synthetic_recorder(path: Path) -> Recorder:
    """The recorder of the synthetic run, writing to ``path``."""
    return Recorder(
        path,
        scenario_name="synthetic",
        scenario_text=SCENARIO_TEXT,
        version="0.1.0",
        plant="analytic",
        names=NAMES,
        R_lo=R_LO,
        R_hi=R_HI,
        offsets=OFFSETS,
        rate_hz=RATE_HZ,
        extra_static={"seed": "7"},
    )


def write_run(
    path: Path, *, b: np.ndarray, t_stop: float | None = None, duration: float = 10.0
) -> Run:
    """Write the synthetic run; stop it (status ``stopped``) at ``t_stop`` if given."""
    rec = synthetic_recorder(path)
    k_end = round(duration * CONTROL_HZ) if t_stop is None else round(t_stop * CONTROL_HZ)
    t = np.arange(k_end + 1) / CONTROL_HZ
    for t_k, series in zip(t, synthetic_ticks(t, b), strict=True):
        rec.log_tick(float(t_k), series)
    t_end = k_end / CONTROL_HZ
    if t_stop is None:
        rec.close(status="completed", reason=None)
    else:
        reason = "safety disc overlap robot_01-robot_02"
        rec.log_event(t_end, "stop", reason)
        rec.close(status="stopped", reason=reason)
    return Run(path, b, t_end, k_end + 1)


B_SAFE = np.array([0.0, 0.2, -0.2, 0.0])
B_COLLIDE = np.array([0.0, 0.3, -0.3, 0.0])


def expected_settle_time() -> float:
    """Robot 0 has the largest |e_i| = 0.5 f(t); it leaves 0.1 m for good after t = tau."""
    return brentq(lambda t: 0.5 * f(t) - 0.1, TAU, 10.0)
