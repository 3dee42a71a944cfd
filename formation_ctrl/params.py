"""Physical parameters of a differential-drive robot and the constants of [Do2008] they imply.

The plant and the testbed may know these; the controller never does (Assumption 1.3):
it only sees ``r, a, b`` (:class:`RobotDims` in ``formation_ctrl.control``) and its
adaptive estimate of :attr:`DiffDriveParams.Theta`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DiffDriveParams:
    """Section V of [Do2008] by default. SI units.

    r: wheel radius [m]; b: half axle length [m]; a: P0 -> centre of mass P_c [m];
    m_c: body mass [kg]; m_w: mass of one wheel with motor [kg];
    I_c: body inertia about the vertical axis through P_c [kg m^2];
    I_w: wheel + rotor inertia about the axle [kg m^2];
    I_m: wheel + rotor inertia about a wheel diameter [kg m^2];
    d11, d22: viscous damping of wheel 1 (right) and wheel 2 (left) [N m s/rad].
    """

    r: float = 0.15
    b: float = 0.5
    a: float = 0.3
    m_c: float = 30.0
    m_w: float = 1.0
    I_c: float = 15.625
    I_w: float = 0.005
    I_m: float = 0.0025
    d11: float = 10.0
    d22: float = 10.0

    @property
    def m(self) -> float:
        """Eq. (3): m = m_c + 2 m_w [kg]."""
        return self.m_c + 2.0 * self.m_w

    @property
    def I(self) -> float:
        """Eq. (3): I = m_c a^2 + 2 m_w b^2 + I_c + 2 I_m [kg m^2] (yaw inertia about P0)."""
        return self.m_c * self.a**2 + 2.0 * self.m_w * self.b**2 + self.I_c + 2.0 * self.I_m

    @property
    def c(self) -> float:
        """Eq. (3): c = r^2 m_c a / (2 b)."""
        return self.r**2 * self.m_c * self.a / (2.0 * self.b)

    @property
    def m11(self) -> float:
        """Eq. (3): m11 = r^2 (m b^2 + I) / (4 b^2) + I_w."""
        return self.r**2 * (self.m * self.b**2 + self.I) / (4.0 * self.b**2) + self.I_w

    @property
    def m12(self) -> float:
        """Eq. (3): m12 = r^2 (m b^2 - I) / (4 b^2)."""
        return self.r**2 * (self.m * self.b**2 - self.I) / (4.0 * self.b**2)

    @property
    def M_bar(self) -> np.ndarray:
        """Eq. (6): diag(m11 + m12, m11 - m12)."""
        return np.diag([self.m11 + self.m12, self.m11 - self.m12])

    @property
    def D_bar(self) -> np.ndarray:
        """Eq. (6): [[d11bar, d12bar], [d21bar, d22bar]]."""
        s, dlt = 0.5 * (self.d11 + self.d22), self.d11 - self.d22
        return np.array([[s, 0.5 * self.b * dlt], [dlt / (2.0 * self.b), s]])

    @property
    def B_w(self) -> np.ndarray:
        """Eq. (4): B = (1/r) [[1, b], [1, -b]], wheel speeds = B @ [v, w]."""
        return np.array([[1.0, self.b], [1.0, -self.b]]) / self.r

    @property
    def Theta(self) -> np.ndarray:
        """The true parameter vector of derivation.md §5 (8 terms).

        [b c, d11bar, d12bar, m11bar, c/b, d21bar, d22bar, m22bar].
        """
        D = self.D_bar
        M = self.M_bar
        return np.array(
            [self.b * self.c, D[0, 0], D[0, 1], M[0, 0], self.c / self.b, D[1, 0], D[1, 1], M[1, 1]]
        )


PAPER_ROBOT = DiffDriveParams()
"""The robot of Section V of [Do2008]."""
