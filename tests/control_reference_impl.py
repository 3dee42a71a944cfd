"""An independent, plain-loop implementation of the law, straight from equations.md.

Per robot, per neighbour, Python floats and 2-vectors, its own bump/beta, psi and
s/c/s'/c' formulas: it shares no code with formation_ctrl.control, so agreement between the
two is evidence, not tautology. Used by tests only.
"""

from __future__ import annotations

import math

import numpy as np


def beta_scalar(s: float, A: float, B: float, p: int) -> tuple[float, float, float, float]:
    """derivation.md §1-§2 for the polynomial bump: (beta, beta', beta'', beta''')."""
    if s >= B:
        return 0.0, 0.0, 0.0, 0.0
    assert s > A, "collision in a reference snapshot"
    L = B - A
    t = (s - A) / L
    n = 2 * p + 1
    one_minus_h = sum(math.comb(n, j) * t**j * (1 - t) ** (n - j) for j in range(p + 1, n + 1))
    h = sum(math.comb(n, j) * t**j * (1 - t) ** (n - j) for j in range(0, p + 1))
    K = math.factorial(n) / math.factorial(p) ** 2
    P1 = p * t ** (p - 1) * (1 - t) ** (p - 1) * (1 - 2 * t)
    P2 = p * t ** (p - 2) * (1 - t) ** (p - 2) * ((p - 1) * (1 - 2 * t) ** 2 - 2 * t * (1 - t))
    P0 = t**p * (1 - t) ** p
    h1, h2, h3 = -K * P0 / L, -K * P1 / L**2, -K * P2 / L**3
    g = one_minus_h
    return (
        h / g,
        h1 / g**2,
        (h2 * g + 2 * h1**2) / g**3,
        h3 / g**2 + 6 * h1 * h2 / g**3 + 6 * h1**3 / g**4,
    )


def psi_scalar(name: str, x: float) -> tuple[float, float, float]:
    if name == "arctan":
        return math.atan(x), 1 / (1 + x * x), -2 * x / (1 + x * x) ** 2
    th = math.tanh(x)
    return th, 1 - th * th, -2 * th * (1 - th * th)


def trig_scalar(x: float) -> tuple[float, float, float, float]:
    """s, c, s', c' of derivation.md §3 (series below 1e-2, closed forms above)."""
    if abs(x) < 1e-2:
        x2 = x * x
        return (
            1 - x2 / 6 + x2 * x2 / 120,
            -x / 2 + x * x2 / 24 - x * x2 * x2 / 720,
            -x / 3 + x * x2 / 30 - x * x2 * x2 / 840,
            -0.5 + x2 / 8 - x2 * x2 / 144,
        )
    return (
        math.sin(x) / x,
        (math.cos(x) - 1) / x,
        (x * math.cos(x) - math.sin(x)) / x**2,
        (1 - math.cos(x) - x * math.sin(x)) / x**2,
    )


def cross(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def reference_law(
    pose,
    vel,
    theta_hat,
    offsets,
    ref,
    k0,
    k,
    L,
    Gamma,
    a_ij,
    b_ij,
    r,
    b,
    psi="arctan",
    p=4,
    neighbours=None,
):
    """The whole law for N robots, one robot and one neighbour at a time.

    ``k`` (N,), ``L`` (N,2,2), ``Gamma`` (N,8,8), ``a_ij, b_ij`` (N,N), ``r, b`` (N,).
    Returns a dict of (N, ...) arrays named like TeamOutput's fields.
    """
    N = len(pose)
    q = [np.array(pose[i][:2], dtype=float) for i in range(N)]
    phi = [float(pose[i][2]) for i in range(N)]
    v = [float(vel[i][0]) for i in range(N)]
    w = [float(vel[i][1]) for i in range(N)]
    hd = [np.array([math.cos(phi[i]), math.sin(phi[i])]) for i in range(N)]
    if neighbours is None:
        neighbours = [
            [j for j in range(N) if j != i and np.linalg.norm(q[i] - q[j]) < b_ij[i][j]]
            for i in range(N)
        ]
    else:
        neighbours = [[j for j in range(N) if j != i and neighbours[i][j]] for i in range(N)]
    uod, uod1, uod2 = ref.u_od, ref.u_od_dot, ref.u_od_ddot
    qod1, qod2, qod3 = ref.q_od_dot, ref.q_od_ddot, ref.q_od_dddot
    bet = {}
    for i in range(N):
        for j in neighbours[i]:
            qij = q[i] - q[j]
            bet[i, j] = beta_scalar(
                0.5 * float(qij @ qij), 0.5 * a_ij[i][j] ** 2, 0.5 * b_ij[i][j] ** 2, p
            )
    theta = [hd[i] * v[i] for i in range(N)]  # vartheta

    def D_Omega(i, z):
        out = z[i] - qod1
        for j in neighbours[i]:
            _, b1, b2, _ = bet[i, j]
            qij, zij = q[i] - q[j], z[i] - z[j]
            out = out + b2 * float(qij @ zij) * qij + b1 * zij
        return out

    S1 = []
    for i in range(N):
        Om = q[i] - (ref.q_od + offsets[i])
        for j in neighbours[i]:
            Om = Om + bet[i, j][1] * (q[i] - q[j])
        ps = [psi_scalar(psi, Om[0]), psi_scalar(psi, Om[1])]
        Ps = np.array([ps[0][0], ps[1][0]])
        Ps1 = np.array([ps[0][1], ps[1][1]])
        Ps2 = np.array([ps[0][2], ps[1][2]])
        u = -k0 * uod**2 * Ps + qod1
        e_par = np.array([math.cos(ref.phi_od), math.sin(ref.phi_od)])
        e_perp = np.array([-math.sin(ref.phi_od), math.cos(ref.phi_od)])
        a_phi = ref.phi_od + math.atan2(float(e_perp @ u), float(e_par @ u))
        a_v = math.hypot(u[0], u[1])
        Omd = D_Omega(i, theta)
        ud = -k0 * (2 * uod * uod1 * Ps + uod**2 * Ps1 * Omd) + qod2
        usq = float(u @ u)
        g = (-k0 * uod**2 / usq) * np.array([-u[1] * Ps1[0], u[0] * Ps1[1]])
        S1.append(
            dict(
                Om=Om,
                Ps=Ps,
                Ps1=Ps1,
                Ps2=Ps2,
                u=u,
                a_phi=a_phi,
                a_v=a_v,
                Omd=Omd,
                ud=ud,
                usq=usq,
                a_phi_dot=cross(u, ud) / usq,
                a_v_dot=float(u @ ud) / a_v,
                g=g,
                phi_ie=phi[i] - a_phi,
            )
        )
    nu = [hd[i] * S1[i]["a_v"] for i in range(N)]
    nud = [
        np.array([-hd[i][1], hd[i][0]]) * w[i] * S1[i]["a_v"] + hd[i] * S1[i]["a_v_dot"]
        for i in range(N)
    ]
    res = {
        key: []
        for key in (
            "tau",
            "theta_hat_dot",
            "Omega",
            "alpha_phi",
            "alpha_v",
            "alpha_w",
            "alpha_v_dot",
            "alpha_w_dot",
            "phi_ie",
            "sigma",
            "D_nu_alpha_phi",
        )
    }
    for i in range(N):
        d = S1[i]
        Om, u, ud, usq, a_v, a_vd, pe = (
            d["Om"],
            d["u"],
            d["ud"],
            d["usq"],
            d["a_v"],
            d["a_v_dot"],
            d["phi_ie"],
        )
        W = D_Omega(i, nu)
        U = -k0 * (2 * uod * uod1 * d["Ps"] + uod**2 * d["Ps1"] * W) + qod2
        Anu = cross(u, U) / usq
        ea = np.array([math.cos(d["a_phi"]), math.sin(d["a_phi"])])
        eap = np.array([-ea[1], ea[0]])
        s, c, s1, c1 = trig_scalar(pe)
        F = a_v * (c * float(Om @ ea) + s * float(Om @ eap))
        a_w = -k[i] * pe - F + Anu
        ped = w[i] - d["a_phi_dot"]
        Wd = nud[i] - qod2
        for j in neighbours[i]:
            _, b1, b2, b3 = bet[i, j]
            qij = q[i] - q[j]
            thij, nuij, nudij = theta[i] - theta[j], nu[i] - nu[j], nud[i] - nud[j]
            Wd = (
                Wd
                + b3 * float(qij @ thij) * float(qij @ nuij) * qij
                + b2
                * (
                    (float(thij @ nuij) + float(qij @ nudij)) * qij
                    + float(qij @ nuij) * thij
                    + float(qij @ thij) * nuij
                )
                + b1 * nudij
            )
        Omd = d["Omd"]
        Ud = (
            -k0
            * (
                2 * (uod1**2 + uod * uod2) * d["Ps"]
                + 2 * uod * uod1 * d["Ps1"] * (Omd + W)
                + uod**2 * d["Ps2"] * Omd * W
                + uod**2 * d["Ps1"] * Wd
            )
            + qod3
        )
        Ad = (cross(ud, U) + cross(u, Ud)) / usq - 2 * cross(u, U) * float(u @ ud) / usq**2
        Fd = a_vd * (c * float(Om @ ea) + s * float(Om @ eap)) + a_v * (
            (c1 * float(Om @ ea) + s1 * float(Om @ eap)) * ped
            + c * float(Omd @ ea)
            + s * float(Omd @ eap)
            + (c * float(Om @ eap) - s * float(Om @ ea)) * d["a_phi_dot"]
        )
        a_wd = -k[i] * ped - Fd + Ad
        Phi = np.array(
            [
                [w[i] ** 2, -a_v, -a_w, -a_vd, 0, 0, 0, 0],
                [0, 0, 0, 0, -v[i] * w[i], -a_v, -a_w, -a_wd],
            ]
        )
        sig = Om - pe * d["g"]
        for j in neighbours[i]:
            _, b1, b2, _ = bet[i, j]
            qij = q[i] - q[j]
            Mij = b1 * np.eye(2) + b2 * np.outer(qij, qij)
            sig = sig - (pe * d["g"] - S1[j]["phi_ie"] * S1[j]["g"]) @ Mij
        varpi = np.array([v[i] - a_v, w[i] - a_w])
        inner = -L[i] @ varpi - Phi @ theta_hat[i] - np.array([float(sig @ hd[i]), pe])
        Bw = np.array([[1, b[i]], [1, -b[i]]]) / r[i]
        res["tau"].append(Bw @ inner)
        res["theta_hat_dot"].append(Gamma[i] @ Phi.T @ varpi)
        for key, val in (
            ("Omega", Om),
            ("alpha_phi", d["a_phi"]),
            ("alpha_v", a_v),
            ("alpha_w", a_w),
            ("alpha_v_dot", a_vd),
            ("alpha_w_dot", a_wd),
            ("phi_ie", pe),
            ("sigma", sig),
            ("D_nu_alpha_phi", Anu),
        ):
            res[key].append(val)
    return {key: np.array(val) for key, val in res.items()}
